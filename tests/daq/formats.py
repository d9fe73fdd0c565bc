"""Each format's own library writes the Jeffcott run (tests/daq/jeffcott.py) as a DAQ file would hold it."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from jeffcott import SAMPLE_RATE


def write_csv(path: Path, channels: dict, delimiter: str = ",", decimal: str = ".") -> Path:
    names = list(channels)
    rows = np.column_stack([channels[n] for n in names])
    with open(path, "w", newline="") as f:
        f.write(delimiter.join(names) + "\n")
        for row in rows:
            text = delimiter.join(repr(float(v)) for v in row)
            f.write((text.replace(".", ",") if decimal == "," else text) + "\n")
    return path


def write_tsv_decimal_comma(path: Path, channels: dict) -> Path:
    return write_csv(path, channels, delimiter="\t", decimal=",")


def write_tdms(path: Path, channels: dict, segment: int = 5000) -> Path:
    """Group "Rig", one channel per signal with the waveform properties, in several segments."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    names = [n for n in channels if n != "Time"]
    n = channels[names[0]].size
    props = {"wf_increment": 1.0 / SAMPLE_RATE, "wf_start_offset": 0.0,
             "wf_start_time": np.datetime64("2026-05-04T10:00:00", "us")}
    with TdmsWriter(path) as writer:
        for a in range(0, n, segment):
            objects = [RootObject({"name": "jeffcott"}), GroupObject("Rig")]
            objects += [ChannelObject("Rig", name, channels[name][a:a + segment], properties=props) for name in names]
            writer.write_segment(objects)
    return path


def write_tdms_float32(path: Path, channels: dict) -> Path:
    """The same TDMS in single precision (tdsTypeSingleFloat), as many DAQ cards store it."""
    return write_tdms(path, {k: v.astype(np.float32) for k, v in channels.items()})


def write_hdf5(path: Path, channels: dict) -> Path:
    import h5py

    with h5py.File(path, "w") as f:
        group = f.create_group("run")
        group.attrs["sample_rate"] = SAMPLE_RATE
        for name, values in channels.items():
            group.create_dataset(name.replace(" ", "_"), data=values, chunks=True)
    return path


def mat_name(name: str) -> str:
    return name.replace(" ", "_")


def write_mat5(path: Path, channels: dict) -> Path:
    import scipy.io

    scipy.io.savemat(path, {mat_name(n): v.reshape(-1, 1) for n, v in channels.items()})
    return path


def write_mat73(path: Path, channels: dict) -> Path:
    """A v7.3 MAT-file as MATLAB writes it: HDF5 with a 512-byte user block holding the MATLAB
    header, each column vector a (1, n) dataset with its MATLAB_class."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as f:
        for name, values in channels.items():
            ds = f.create_dataset(mat_name(name), data=values.reshape(1, -1))
            ds.attrs["MATLAB_class"] = np.bytes_("double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon May  4 10:00:00 2026 HDF5 schema 1.00 ."
    with open(path, "r+b") as f:
        f.write(header.ljust(116, b" ") + b"\x00" * 8 + b"\x00\x02IM")
    return path


def write_uff58(path: Path, channels: dict) -> Path:
    """Binary double-precision records; UFF58 prints the abscissa increment with 6 significant
    digits, so the file's sample rate is good to about 1e-6."""
    import pyuff

    path.unlink(missing_ok=True)
    uff = pyuff.UFF(str(path))
    labels = dict(id3="", id4="", id5="", func_id=0, ver_num=0, load_case_id=0, rsp_ent_name="probe",
                  ref_ent_name="none", z_axis_value=0.0, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
                  abscissa_temp_unit_exp=0, abscissa_axis_lab="Time", ordinate_len_unit_exp=0,
                  ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0, ordinate_axis_lab="Voltage",
                  orddenom_spec_data_type=0, orddenom_len_unit_exp=0, orddenom_force_unit_exp=0,
                  orddenom_temp_unit_exp=0, orddenom_axis_lab="", orddenom_axis_units_lab="",
                  z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0,
                  z_axis_axis_lab="", z_axis_axis_units_lab="")
    for i, (name, values) in enumerate((n, v) for n, v in channels.items() if n != "Time"):
        dset = pyuff.prepare_58(
            binary=1, id1=name, id2="jeffcott", func_type=1, rsp_node=i + 1, rsp_dir=1, ref_node=0, ref_dir=0,
            ord_data_type=4, num_pts=values.size, abscissa_spacing=1, abscissa_min=0.0,
            abscissa_inc=1.0 / SAMPLE_RATE, data=values, x=np.arange(values.size) / SAMPLE_RATE,
            abscissa_spec_data_type=17, ordinate_spec_data_type=1, ordinate_axis_units_lab="V",
            abscissa_axis_units_lab="s", return_full_dict=True)
        dset.update({k: v for k, v in labels.items() if dset.get(k) is None})
        uff.write_sets(dset, mode="add")   # pyuff's "overwrite" of a list loses its first set
    return path


def write_mdf4(path: Path, channels: dict) -> Path:
    from asammdf import MDF, Signal

    t = channels["Time"]
    mdf = MDF(version="4.10")
    mdf.append([Signal(v, t, name=n, unit="V") for n, v in channels.items() if n != "Time"], comment="jeffcott")
    mdf.save(path, overwrite=True)
    return path

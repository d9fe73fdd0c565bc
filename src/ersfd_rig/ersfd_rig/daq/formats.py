"""The DAQ formats' names: what ``import`` reads (by extension or ``--format``) and ``export`` writes.

Constants only, so the commands can offer them as choices without loading a reader.
"""
IMPORT_FORMATS = ("tdms", "csv", "tsv", "hdf5", "mat", "uff58", "mdf4")
EXTENSIONS = {".tdms": "tdms", ".csv": "csv", ".txt": "csv", ".tsv": "tsv", ".h5": "hdf5", ".hdf5": "hdf5",
              ".hdf": "hdf5", ".mat": "mat", ".uff": "uff58", ".unv": "uff58", ".58": "uff58", ".uff58": "uff58",
              ".mf4": "mdf4", ".mdf": "mdf4"}
EXPORT_FORMATS = ("csv", "tdms", "hdf5", "mat", "uff58")
EXPORT_UNITS = ("si", "volts")   # probe channels as displacement [m] or probe voltage [V]

"""The keys of a bag's ``custom_data`` (rosbag2 metadata: string -> string) that ersfd-rig
writes and reads, in one place: the run-up and the fleet write the rig there, a DAQ import its
provenance and operating range, the offline analysis reads them back. ROS-free, no numpy, so a
command names them before it loads the analysis.
"""
PARAMETERS_KEY = "ersfd_rig.parameters"
"""The rig parameters as YAML (``RigParameters.to_dict``)."""
OPERATING_RANGE_KEY = "ersfd_rig.operating_range"
"""YAML ``[N_min, N_max]``, rad/s: the separation margins' operating range."""
IMPORT_KEY = "ersfd_rig.import"
"""The provenance of an imported recording (YAML mapping)."""

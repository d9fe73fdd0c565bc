"""The size of the fit's multi-start, apart from the fit (ROS-free, no numpy or scipy), so that
``ersfd-rig identify --help`` shows the default without loading the solver.

:data:`DEFAULT_STARTS`: the rig file's start and one off it (the linear unbalance step takes the
phase's periodicity away; more starts for a film with jumps: ``--starts N``).
"""
DEFAULT_STARTS = 2

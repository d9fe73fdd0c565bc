"""One module per ``ersfd-rig`` subcommand (see :mod:`ersfd_rig.cli`).

``--help`` imports every command module to list them, so a command imports what loads numba,
scipy, rerun, matplotlib, dask or the ROS side inside the function that runs it, with a
``# lazy:`` reason; the standard library, yaml and the light helpers go at the top
(docs/design.md, Imports).
"""

HELPERS = ("common", "progress")
"""Modules here that are not subcommands: what the commands share, the terminal progress bar."""

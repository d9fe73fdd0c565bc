"""One module per ``ersfd-rig`` subcommand (see :mod:`ersfd_rig.cli`).

The deferred imports that keep ``ersfd-rig --help`` fast: a command module imports only the
standard library and :mod:`.common` at its top, and everything else (numpy, physics, analysis,
views with matplotlib and rerun, ROS: rclpy, ersfd_msgs, the launcher and the nodes) inside the
function that runs the command, because ``--help`` imports every command module to list them.
"""

HELPERS = ("common", "progress")
"""Modules here that are not subcommands: what the commands share, the terminal progress bar."""

"""Where the Foxglove bridge listens unless told otherwise (the node and ``ersfd-rig bridge``).

A module of its own, without ROS, so that the command's ``--help`` names the defaults without
importing the node.
"""
DEFAULT_HOST = "127.0.0.1"   # loopback: any other address only when asked
DEFAULT_PORT = 8765          # Foxglove's default WebSocket port

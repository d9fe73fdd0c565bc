"""The rig's message type names as rosbag2 and MCAP store them ("package/msg/Type").

The one home of these strings: the recorder, the player, the offline analysis and the commands
look topics up by them.
"""
PROBE_TYPE = "ersfd_msgs/msg/ProbeBlock"
FORCES_TYPE = "ersfd_msgs/msg/BearingForces"
SETPOINT_TYPE = "ersfd_msgs/msg/SpeedSetpoint"
FAULT_TYPE = "ersfd_msgs/msg/FaultEvent"
CURVE_TYPE = "ersfd_msgs/msg/AmplitudeFrequencyCurve"

"""DAQ files in and out: a physical rig's run-ups as the rig's recordings, and back.

ROS-free (imports physics, the recording core and analysis): :mod:`channel_map` (the YAML map),
:mod:`source` (the one streaming interface, readers by format), one reader module per format,
:mod:`keyphasor` (pulses -> shaft angle and speed), :mod:`probe_conversion` (volts -> m),
:mod:`runout` (slow-roll 1X vector), :mod:`cdr_messages` (the rig's messages serialized without
rclpy), :mod:`importer` (with :mod:`time_base`, :mod:`sample_conversion`, :mod:`probe_blocks`,
:mod:`bag_layout`, :mod:`import_result`) and :mod:`exporter`.
"""

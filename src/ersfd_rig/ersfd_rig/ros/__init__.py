"""The ROS side's shared parts, below the nodes: what every node and ROS client of the rig uses.

lean_node (the rig's node class: no default QoS event handlers to visit on every wake-up),
qos_profiles (the rig's QoS profiles), draining_subscription (a subscription that takes its
whole queue per wake-up), parameters (declared parameters with ranges) and rig_parameters (the
rig file as node parameters), message_fields (numpy <-> message fields, stamps, finite values),
shutdown (SIGINT/SIGTERM as a stop request), node_process (a node process's main), progress_reporter
(a required consumer's side of the back-pressure), heap_reserve (a node's heap for the blocks in
flight, taken at start), launcher (the node set as processes, and the Fast DDS settings of the
rig's processes), recorded_qos and recorded_types (a recording's QoS and definitions as rclpy
sees them), player (a recording replayed into ROS), shm_segments (dead participants'
shared-memory segments removed) and socket_buffers (a node process's UDP receive buffers).
"""

"""ROS-free pacing of the rig's streams: the back-pressure window between a producer of probe
blocks and its required consumers, the simulator's block sizes, cadences and real-time pace, and
its bearing-force sample grid (force_sampling).
The ROS side (the simulator node, the player) applies them; they are tested without ROS or real
time (clock and sleep passed in)."""

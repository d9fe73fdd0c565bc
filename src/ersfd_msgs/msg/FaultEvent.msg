# A fault injected into the rig (ersfd_rig.physics.faults), published by the simulator when it
# takes effect, so recordings and monitoring tools see the known cause beside the alarms.
#
# While a keyphasor_loss fault lasts, ProbeBlock.shaft_angles and shaft_speeds are empty (no
# once-per-turn reference, no speed): the analysis pauses the order-tracked curve.

std_msgs/Header header              # stamp: simulated time at which the fault took effect

string kind                         # 1, blade_loss | rub | oil_loss | probe | keyphasor_loss
string spec                         # 1, the fault as written, e.g. "blade_loss:delta=2e-3,angle=60@speed=115"
string description                  # human-readable, with values and units
float64 speed                       # rad/s, spin speed when it took effect
bool active                         # 1, true when the fault begins; false when a timed fault ends

# Amplitude-frequency (Bode) curve of a run: measured order-tracked data, detected critical
# speeds and the model's steady-state theory curves.

std_msgs/Header header              # stamp: simulated time of the newest probe sample included

string source                       # 1, where the data came from, e.g. "run_up", "recording:<path>"
float64[] speeds                    # rad/s, speed grid of the measured data (ascending in a run-up)
ersfd_msgs/ProbeCurve[] channels    # measured 1X / 2X amplitude and phase per channel
ersfd_msgs/CriticalSpeed[] critical_speeds  # detected critical speeds
ersfd_msgs/TheoryCurve[] theory     # theory curves (may be empty)
float64 operating_speed             # rad/s, speed used for the separation margins

# The probe blocks behind this curve, since it started: one message, one state (the analysis
# node's /diagnostics status carries the same counts, but on another topic, so it can arrive
# before or after the curve it belongs to). 0 in curves recorded before these fields existed.
uint64 revolutions                  # 1, completed revolutions accumulated
uint64 blocks_received              # 1, probe blocks taken
uint64 blocks_lost                  # 1, probe blocks missing from the sequence
uint64 samples_received             # 1, samples per channel taken
uint64 blocks_paused                # 1, blocks taken without a shaft-angle reference (keyphasor lost)

# Amplitude-frequency (Bode) curve of a run: measured order-tracked data, detected critical
# speeds and the model's steady-state theory curves.

std_msgs/Header header              # stamp: simulated time of the newest probe sample included

string source                       # 1, where the data came from, e.g. "run_up", "recording:<path>"
float64[] speeds                    # rad/s, speed grid of the measured data (ascending in a run-up)
ersfd_msgs/ProbeCurve[] channels    # measured 1X / 2X amplitude and phase per channel
ersfd_msgs/CriticalSpeed[] critical_speeds  # detected critical speeds
ersfd_msgs/TheoryCurve[] theory     # theory curves (may be empty)
float64 operating_speed             # rad/s, speed used for the separation margins

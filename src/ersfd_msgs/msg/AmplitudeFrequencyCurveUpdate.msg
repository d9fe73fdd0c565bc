# The cells of the amplitude-frequency (Bode) curve that changed, published as soon as probe
# blocks complete shaft revolutions; amplitude_frequency_curve carries the whole curve with its
# critical speeds and theory, less often. As map_msgs/OccupancyGridUpdate is to /map: a client
# keeps the latest full curve and replaces the cells an update names.
#
# The curve is accumulated on a speed grid: cell i holds the revolutions whose mean speed lies
# in [i * speed_resolution, (i + 1) * speed_resolution); its point is their mean speed and mean
# 1X / 2X vector. sequence restarts at 0 when a new curve starts (a new run-up ramp): a client
# then drops what it holds. A gap in sequence means updates were missed; the next full curve
# (its header.stamp >= this stamp) has every cell.

std_msgs/Header header              # stamp: simulated time of the newest probe sample included

string source                       # 1, as AmplitudeFrequencyCurve.source
uint64 sequence                     # 1, +1 per update of this curve; 0 = the first update of a new curve
float64 speed_resolution            # rad/s, width of a speed grid cell
int64[] cells                       # 1, index i of each changed cell, ascending
float64[] speeds                    # rad/s, mean speed of each changed cell
uint32[] revolution_counts          # 1, revolutions accumulated in each changed cell
ersfd_msgs/ProbeCurve[] channels    # per channel: 1X / 2X amplitude and phase at speeds
uint64 revolutions                  # 1, completed revolutions in the whole curve so far

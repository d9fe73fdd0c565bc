# Forces at the rotor's supports and in the damper: a block of samples on one time base.
#
# Sample k of every array was taken at t_k = header.stamp + k / sample_rate (s, simulated time).
# Every per-sample array has `samples` entries, except support_force_x/y with 3 per sample:
#   support_force_x[3 * k + i] is the x force of support i + 1 at sample k.
# A block holds the samples of one `force_period` of the simulator (default 0.1 s): one message
# per period rather than per sample, since every message costs each subscriber a callback.
#
# Sign conventions (see docs/model.md):
# - support_force_* and damper_force_x/y are the forces the support/film exerts ON THE SHAFT,
#   in the rig frame (x, y), N.
# - damper_force_radial F_r (paper eq. 10): positive = restoring (points from the journal
#   towards the damper centre, i.e. opposes the eccentricity).
# - damper_force_tangential F_t (paper eq. 11): positive = opposes forward whirl (damping).
# - seepage_velocity v_d: positive = outflow through the elastic ring's seepage holes
#   (lowers the film pressure).
# Supports are numbered as in the paper: 1 at z = l1 + l2, 2 at z = l2 (parallel to the
# ERSFD), 3 at z = -l3.

# Elastic ring contact state (paper eq. 1-5)
uint8 SUSPENSION = 0                # ring floats, inner and outer films both squeeze
uint8 INNER_BOSSES = 1              # inner bosses touch, outer film squeezes
uint8 OUTER_BOSSES = 2              # outer bosses touch, inner film squeezes
uint8 BOTH_BOSSES = 3               # both boss rows touch, only the inner film squeezes

std_msgs/Header header              # stamp: simulated time of sample 0

float64 sample_rate                 # Hz, force samples per simulated second
uint32 samples                      # 1, number of samples in this block

float64[] support_force_x           # N, x force of supports 1, 2, 3 on the shaft, [3 k + i]
float64[] support_force_y           # N, y force of supports 1, 2, 3 on the shaft, [3 k + i]

float64[] damper_force_radial       # N, F_r, positive restoring
float64[] damper_force_tangential   # N, F_t, positive opposes forward whirl
float64[] damper_force_x            # N, film force on the journal along x (paper eq. 12)
float64[] damper_force_y            # N, film force on the journal along y (paper eq. 12)

float64[] eccentricity              # m, journal eccentricity e at the damper station
float64[] eccentricity_ratio        # 1, eps = e / c_s, over the clearance the journal squeezes in the ring state (c_s = damper.clearance c except in a forced inner_bosses/outer_bosses state)
float64[] whirl_rate                # rad/s, journal precession rate phidot (negative = backward)
float64[] damper_displacement_x     # m, journal displacement x_d at the damper station (z = l2)
float64[] damper_displacement_y     # m, journal displacement y_d at the damper station
float64[] ring_displacement_x       # m, elastic ring centre x_r (damper.ring_state dynamic; else 0)
float64[] ring_displacement_y       # m, elastic ring centre y_r (damper.ring_state dynamic; else 0)
float64[] seepage_velocity          # m/s, v_d of the inner film, positive = outflow: damper.seepage_velocity, or with damper.seepage holes the flow the film pressures drive through the holes

uint8[] contact_state               # 1, one of SUSPENSION, INNER_BOSSES, OUTER_BOSSES, BOTH_BOSSES
bool[] rub                          # 1, true while the journal has taken up its play (eps > 1: e > c_s)
float64[] rub_force                 # N, radial contact force on the journal while rub is true, else 0
uint64[] contact_event_count        # 1, cumulative number of rub events since the run started

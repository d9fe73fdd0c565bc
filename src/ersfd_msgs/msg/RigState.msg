# Overall state of the virtual rig, published at a low rate.

# status
uint8 STATUS_IDLE = 0               # initialized, not integrating
uint8 STATUS_RUNNING = 1            # integrating and publishing
uint8 STATUS_PAUSED = 2             # integration halted, state kept
uint8 STATUS_DIVERGED = 3           # integration failed (DivergenceError); see message
uint8 STATUS_STOPPED = 4            # run finished or shut down
uint8 STATUS_ERROR = 5              # configuration or other error; see message

# damper_type
uint8 DAMPER_NONE = 0               # no film: linear supports only
uint8 DAMPER_SFD = 1                # plain squeeze film damper
uint8 DAMPER_ERSFD = 2              # elastic ring squeeze film damper

std_msgs/Header header              # stamp: wall time of publication

builtin_interfaces/Duration sim_time  # s, simulated time since the run started
float64 speed                       # rad/s, spin speed omega
float64 acceleration                # rad/s^2, spin acceleration alpha
float64 shaft_angle                 # rad, unwrapped spin angle phi
float64 real_time_factor            # 1, simulated seconds per wall-clock second

uint8 damper_type                   # 1, one of DAMPER_*
uint8 contact_state                 # 1, BearingForces.SUSPENSION .. BOTH_BOSSES
float64 eccentricity_ratio          # 1, eps = e / c_s at the damper station (see BearingForces.eccentricity_ratio)
uint64 contact_event_count          # 1, cumulative rub events

uint8 status                        # 1, one of STATUS_*
string message                      # human-readable detail (reason for DIVERGED/ERROR)

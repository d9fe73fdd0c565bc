# Steady-state (frequency-domain) amplitude-frequency curve of the model.
# Arrays have one entry per solution point; several points can share a speed (jump region).

string method                       # 1, how it was computed, e.g. "exact_circular", "single_mode_averaging"
string station_name                 # 1, where the amplitude applies, e.g. "damper", "disk"
float64[] speeds                    # rad/s
float64[] amplitudes                # m, radius of the circular synchronous orbit
float64[] phases                    # rad, phase lag behind the unbalance
bool[] stable                       # 1, true if the point is stable (rotating-frame Jacobian)
float64[] eccentricities            # m, damper orbit radius e of the point (what a slow ramp tracks)
bool[] run_up                       # 1, true for the point a slow run-up follows at its speed
bool[] run_down                     # 1, true for the point a slow run-down follows at its speed

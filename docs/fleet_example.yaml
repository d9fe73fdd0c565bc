# A fleet of four rigs (ersfd_rig/fleet/schema.py documents every key; SI units: s, rad/s, m, kg m).
seed: 7
base: null                  # every rig starts from the paper's Table 1 rig
duration: 3600.0            # s of simulated time
coast_down: {friction: 2.0, viscous: 0.5}     # drag a + b w [N m] of coasts and trips
spreads:
  damper.clearance: {relative: 0.03}
  unbalance.delta: {relative: 0.2}
  unbalance.phase: {uniform: [-3.14159, 3.14159]}
profiles:
  base_load:
    - {ramp: {to: 170.0, duration: 30.0}}
    - {hold: {duration: 3570.0}}
  cycling:
    - {ramp: {to: 165.0, duration: 30.0}}
    - {hold: {duration: 600.0}}
    - {change: {to: 182.0, duration: 20.0}}
    - {hold: {duration: 900.0}}
    - {coast: {}}
    - {ramp: {to: 170.0, duration: 30.0}}
    - {hold: {duration: 1000.0}}
profile: base_load
wear:
  unbalance_growth: {rate: 2.0e-7}              # kg m/s: +0.72 g m an hour
  oil_temperature: {start: 35.0, end: 65.0, time_constant: 900.0, grade: VG32}
  update_interval: 10.0
random_faults:
  mean_interval: 14400.0    # s: one fault in four hours per rig
  kinds: ["rub:clearance=2e-4", "probe:channel=disk_x,mode=stuck"]
  window: [300.0, 3600.0]
rigs:
  - name: north
  - name: south
    profile: cycling
  - name: east
    overrides: {damper.clearance: 2.7e-4}
    faults:
      - {at: 1200.0, fault: "blade_loss:delta=2e-3,angle=90"}
  - name: west
    wear: {clearance_growth: {rate: 1.0e-11}}

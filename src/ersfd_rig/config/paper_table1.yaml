# The default rig: Table 1 of the ERSFD paper, plus what the paper leaves out (marked "not in the
# paper"). SI units throughout; the unit of every key is in the comment. A file given with --config
# must set every key (copy this one); --set key=value overrides single keys, e.g.
#   ersfd-rig curve --set damper.clearance=2.5e-4 --set supports.zeta1=0.05
rotor:
  mass: 643.0               # m [kg], equivalent mass of the rotor (Table 1)
  inertia_diametral: 15.0   # J_d [kg m^2], equatorial moment of inertia (Table 1)
  inertia_polar: 30.0       # J_p [kg m^2], polar moment of inertia (Table 1)
  l1: 0.28                  # l_1 [m], elastic support 1 to elastic support 2 (Table 1)
  l2: 1.28                  # l_2 [m], elastic support 2 (and the ERSFD) to disk centre (Table 1)
  l3: 0.62                  # l_3 [m], disk centre to elastic support 3 (Table 1)
supports:
  stiffness: [1.0e6, 3.0e6, 6.0e6]  # k_1, k_2, k_3 [N/m] (Table 1)
  damping: null             # c_1, c_2, c_3 [N s/m]; null: proportional c_i = beta k_i from zeta1 (not in the paper)
  zeta1: 0.02               # [-] damping ratio of the first mode at rest, used when damping is null (not in the paper)
  model: linear             # linear | rolling_element (eq. 13-14); the paper's numerics use linear supports
bearing:                    # rolling-element bearings of the three supports, used by supports.model = rolling_element (not in the paper)
  kind: ball                # ball (Hertz exponent 3/2) | roller (10/9), eq. 14
  n_elements: 12            # N_b [-], rolling elements per bearing
  inner_race_radius: 0.040  # R_bi [m], inner-race contact radius
  outer_race_radius: 0.060  # R_bo [m], outer-race contact radius
  preload: 5.0e-6           # -delta_0* [m], radial interference of each element at rest (> 0: preloaded)
  stiffness_ratio: 5.0      # [-] bearing radial stiffness / support stiffness k_i; the squirrel cage takes the rest in series
  element_damping: 20.0     # c_j [N s/m], viscous EHL damping of one element contact, eq. 13
damper:
  type: ersfd               # ersfd | sfd: elastic ring squeeze film damper or plain squeeze film damper
  clearance: 3.0e-4         # c [m], radial film clearance (Table 1)
  radius: 0.265             # R [m], journal radius (Table 1)
  length: 0.015             # L [m], damper length (Table 1)
  viscosity: 6.76e-3        # mu [Pa s], oil dynamic viscosity (Table 1)
  boss_height: 0.5e-4       # h_00 [m], height of the ring's inner and outer bosses (Table 1)
  ring_thickness: 3.5e-4    # h_01 [m], thickness of the elastic ring (Table 1)
  seepage_velocity: 0.0     # v_d [m/s], oil velocity through the ring's seepage holes, positive = outflow, lowers the film pressure (eq. 1-2, 10-11)
  ring_state: reduced       # reduced (paper's numerics, e1 = e2 = e3) | dynamic (the ring as its own body) | auto | suspension | inner_bosses | outer_bosses | both_bosses
  boss_count: 12            # n_b [-], bosses per row (inner and outer rows staggered), sets the ring's bending span between bosses (not in the paper)
  ring_modulus: 2.1e11      # E [Pa], Young's modulus of the elastic ring (steel; not in the paper)
  ring_density: 0.0         # rho_r [kg/m^3], of the elastic ring (dynamic ring; steel 7850); 0: massless, quasi-static ring (its inertia time constant is ~1 us; not in the paper)
  seepage: given            # given (v_d = seepage_velocity in both films, as printed in eq. 1-2) | holes (dynamic ring: v_d from the pressure difference across the ring's holes, physics/seepage.py)
  hole_count: 12            # n_h [-], seepage holes through the ring (damper.seepage = holes; not in the paper)
  hole_diameter: 1.0e-3     # d_h [m], diameter of a seepage hole (damper.seepage = holes; not in the paper)
  oil_density: 850.0        # rho [kg/m^3], oil density, for the holes' orifice loss (damper.seepage = holes; not in the paper)
  discharge_coefficient: 0.61  # C_d [-], of a hole as an orifice (sharp-edged; damper.seepage = holes; not in the paper)
  eps_max: 0.995            # [-] the film is evaluated at min(e, eps_max c); beyond e = c a rub contact acts (not in the paper)
  contact_stiffness: 1.0e9  # [N/m] radial stiffness of the rub contact beyond e = c (not in the paper)
unbalance:
  delta: 3.5e-3             # delta [kg m], rotor unbalance (Table 1)
  phase: 0.0                # [rad] angle of the unbalance from the keyphasor mark (not in the paper)
  masses: []                # plane masses (balancing, trial): [{plane: disk | z [m], mass_radius: m r [kg m], angle_deg: [deg] from the keyphasor mark with rotation}] (not in the paper)
operation:
  speed_range: [160.0, 185.0]  # [rad/s] continuous operating speed range for API 684 separation margins (not in the paper: 1.3-1.5 w1, supercritical)
monitoring:                 # vibration severity of the probes' shaft displacement (not in the paper)
  zone_ab: 4800.0           # k_AB [um (r/min)^0.5], zone A/B boundary S_pp = k_AB / sqrt(n) um pk-pk, n in r/min (ISO 7919-3:2009 Annex A, ISO 20816-3)
  zone_bc: 9000.0           # k_BC [um (r/min)^0.5], zone B/C boundary (same source)
  zone_cd: 13200.0          # k_CD [um (r/min)^0.5], zone C/D boundary (same source)
  min_speed_rpm: 1000.0     # [r/min] below this speed the boundaries are held at their value here (the standard starts at 1000 r/min)
  alert: 2.5e-4             # [m pk-pk] API 670 alert set-point (first-level alarm), any speed
  danger: 4.0e-4            # [m pk-pk] API 670 danger set-point (shutdown level), any speed
  probe_ok_min: -18.0       # [V] probe output OK band, low end (API 670 transducer OK check; -24 V supplied probe)
  probe_ok_max: -2.0        # [V] probe output OK band, high end (0 V: open circuit, outside)
probes:                     # virtual proximity probes, an X/Y pair per station (not in the paper)
  - name: damper            # station name used in topic fields and channel names
    station: damper         # damper | disk | support1 | support2 | support3, or an axial position z [m]
    angle_x_deg: 45.0       # [deg] X probe direction from the +x axis toward +y (45 deg right of vertical)
    angle_y_deg: 135.0      # [deg] Y probe direction (45 deg left of vertical)
    sensitivity: 7874.0     # [V/m] probe scale factor (200 mV/mil, API 670)
    gap_voltage: -10.0      # [V] DC gap voltage at the probe's zero position
    noise: 0.0              # [m] rms white measurement noise
    runout: 0.0             # [m] slow-roll electrical/mechanical runout amplitude (1X, fixed to the shaft)
  - name: disk
    station: disk
    angle_x_deg: 45.0
    angle_y_deg: 135.0
    sensitivity: 7874.0
    gap_voltage: -10.0
    noise: 0.0
    runout: 0.0
  - name: support3
    station: support3
    angle_x_deg: 45.0
    angle_y_deg: 135.0
    sensitivity: 7874.0
    gap_voltage: -10.0
    noise: 0.0
    runout: 0.0

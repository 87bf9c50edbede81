# Caribou (Bluefin Odyssey III), EXTENDED configuration (+1.05 m payload section, 3.63 m overall),
# the configuration of all field tests. Source: M. E. Rentschler, S.M. thesis, MIT 2003
# ("§" = section, "T" = table); see /work/shared/reference/caribou.md.
#
# Units: physical scalars carry their unit in the key name (_m, _kg, _kgm2, _mps, _pct, _deg,
# _dps = deg/s, _s, _rpm, _kgpm3, _m2, _m2ps, _mps2, _prad = per radian). Hydrodynamic
# derivatives and gains are named by their thesis symbol and are SI with radians
# (Xuu = X_u|u| in kg/m, Yvdot = Y_v̇ in kg, Muw = M_uw in kg, Nrr = N_r|r| in kg·m²/rad² ...).
#
# Frame (§2.4, §3.2): body x forward, y to PORT, z UP, origin at hull mid-length. Positive theta
# is nose DOWN, positive psi turns the nose to port. vehicle/model/frames.py converts to the bus.
schema: 1                  # vehicle file format version
name: caribou_extended
description: "Odyssey III 'Caribou', extended (field-test) configuration, Rentschler 2003"

water:
  rho_kgpm3: 1025.0        # sea water
  nu_m2ps: 1.190e-06       # 15 °C
  g_mps2: 9.81

geometry:
  length_m: 3.63           # overall, with ring fin (§2)
  diameter_m: 0.533        # Series 58 Gertler 4154 maximum diameter
  # Displaced volume is not published for the extended hull; it follows from m = 632 kg and the
  # 2.2 kg net buoyancy: (632 + 2.2) / 1025 = 0.61873 m³ (checked by the loader against mass).
  volume_m3: 0.61873

mass:
  # m and x_CM as the published linear-model transfer functions imply (§6.3); z_CM from T9.3 A.
  mass_kg: 632.0
  x_cm_m: 0.09
  y_cm_m: 0.0
  z_cm_m: -0.021           # centre of mass BELOW the centre of buoyancy (z up): roll/pitch stable
  # Ixx is not published for the extended hull: the short hull's 12 kg·m² (T2.3) scaled by mass
  # (12 × 632/401.7 ≈ 19). An estimate; with the keel W z_cm and Kup it sets the roll period
  # (2.4 s) and damping ratio (0.01 at 1.5 m/s). `auv model derive --midbody 1.427` (homogeneous
  # water-density solid of the hull, eq. 3.20-3.21): m 641 kg (rho V - 2.2), x_CM 0.084 m,
  # Ixx 20.9, Iyy 475, Izz 475 kg·m².
  Ixx_kgm2: 19.0
  Iyy_kgm2: 469.0          # T9.3 set A
  Izz_kgm2: 469.0          # T9.3 set A

hydrostatics:              # eq. 4.4; B − W = 2.2 kg × g ≈ 22 N (floats up on failure, §2)
  net_buoyancy_kg: 2.2
  x_cv_m: 0.09             # taken equal to x_CM as in the short hull's T2.2 (not published)
  y_cv_m: 0.0
  z_cv_m: 0.0

coefficients:              # T4.4 / T4.5 as published (extended configuration), signs included
  # `auv model derive --midbody 1.427` derives every one of them within 10 % with these signs;
  # each line gives the derived value and its difference (tests/test_vehicle_files.py checks
  # them). The file keeps the published values; Kup, not in the tables, is the derived value.
  # Where the thesis's formulas and tables disagree the tables' sign is kept ("table sign"):
  # the added-mass first moments Yrdot = Nvdot, Zqdot = Mwdot (the formula, eq. 4.19 with x
  # forward, gives the other sign: this hull's added mass lies forward of mid-length) and the
  # cross terms marked below; the field supports the tables (N_ur U = Y_rdot U enters N_r:
  # build-up -525 at 1.3 m/s, T5.12, day-2 fit -520, T9.3 C1_3; the formula's sign, -670).
  # `auv model derive --cross-terms physical` gives the formulas' signs.
  # The added-mass cross terms (Xwq ... Npq) are NOT read by the model: vehicle/model/dynamics.py
  # builds the added-mass Coriolis-centripetal terms from the added-mass matrix (Fossen's
  # C_A(nu), energy conserving), i.e. from Xudot, Yvdot, Zwdot, Kpdot, Mqdot, Nrdot, Yrdot,
  # Zqdot by the §4.3.4 relations with N_pq = M_qdot - K_pdot (§4.3.4 prints K_pdot - M_qdot).
  # So the table's signs of Xwq, Xvr, Ywp, Zvp, Mrp, Npq (opposite to their relations; with them
  # a turn would cost no speed, but the vehicle slowed from 1.5 to 1.3 m/s in the field) stay
  # here for reference only; Yur, Zuq, Muq, Nur and the rest agree with what the model uses.
  # C_A's Munk moment (u·w in M, u·v in N) is LEFT OUT: the body-lift moments Muw, Nuv already
  # contain it (Hoerner), and are used as published.
  # Duct crossflow drag, counted once: the crossflow coefficients Yvv, Nvv, Yrr, Nrr (and their
  # pitch mirrors) contain the ring fin's 1/2 rho A_eff C_Dc = 20.7 kg/m at the duct (x_R);
  # the model's duct force is its lift alone (vehicle/model/dynamics.py).
  Xuu: -15.0    # derive -14.89 (-0.8 %)
  Xudot: -26.2    # derive -26.5 (+1.1 %)
  Xwq: 632.0    # derive 642 (+1.6 %); table sign
  Xqq: 57.0    # derive 56.93 (-0.1 %)
  Xvr: -632.0    # derive -642 (+1.6 %); table sign
  Xrr: 57.0    # derive 56.93 (-0.1 %)
  Yvv: -944.0    # derive -932.8 (-1.2 %); with the ring fin's crossflow drag
  Yrr: -34.0    # derive -33.36 (-1.9 %)
  Yvdot: -632.0    # derive -642 (+1.6 %)
  Yrdot: 57.1    # derive 56.93 (-0.3 %); table sign
  Yur: -26.0    # derive -26.5 (+1.9 %)
  Ywp: -632.0    # derive -642 (+1.6 %); table sign
  Ypq: -57.0    # derive -56.93 (-0.1 %)
  Yuv: -128.0    # derive -128.2 (+0.1 %); body lift
  Zww: -944.0    # derive -932.8 (-1.2 %); with the ring fin's crossflow drag
  Zqq: 34.0    # derive 33.36 (-1.9 %)
  Zwdot: -632.0    # derive -642 (+1.6 %)
  Zqdot: -57.1    # derive -56.93 (-0.3 %); table sign
  Zuq: 26.0    # derive 26.5 (+1.9 %)
  Zvp: 632.0    # derive 642 (+1.6 %); table sign
  Zrp: -57.0    # derive -56.93 (-0.1 %)
  Zuw: -128.0    # derive -128.2 (+0.1 %); body lift
  Kpp: 0.0    # derived 0; T4.5 0; the quadratic skin friction is not needed (vehicle/hull/roll.py)
  Kpdot: 0.0    # derived 0; a body of revolution with a ring has no roll added mass
  # Roll damping, an ADDITION to T4.5 (whose roll row is zero, so an hour of
  # bang-bang deflections spun the roll up to 20 rad/s): K = K_up |u| p with K_up =
  # -pi rho C_f int R^3 dx (hull skin friction; C_f = c_sf = 0.004 of eq. 4.8) - 1/2 rho
  # A_eff C_d0 a^2 (duct friction at its radius a); the ring's lift gives none: a roll
  # moves it along its own surface (vehicle/hull/roll.py). The derived value, exactly.
  Kup: -0.658658355173803
  Mww: 33.0    # derive 30.75 (-6.8 %)
  Mqq: -1027.0    # derive -1016 (-1.1 %)
  Mwdot: -57.1    # derive -56.93 (-0.3 %); table sign
  Mqdot: -458.0    # derive -461.6 (+0.8 %)
  Muq: 57.0    # derive 56.93 (-0.1 %); table sign
  Mvp: 57.0    # derive 56.93 (-0.1 %)
  Mrp: -458.0    # derive -461.6 (+0.8 %); table sign
  Muw: 413.0    # derive 410.1 (-0.7 %); body lift moment, includes the Munk moment
  Nvv: -33.0    # derive -30.75 (-6.8 %)
  Nrr: -1027.0    # derive -1016 (-1.1 %)
  Nvdot: 57.1    # derive 56.93 (-0.3 %); table sign
  Nrdot: -458.0    # derive -461.6 (+0.8 %)
  Nur: 57.0    # derive 56.93 (-0.1 %); table sign
  Nwp: 57.0    # derive 56.93 (-0.1 %)
  Npq: 458.0    # derive 461.6 (+0.8 %); table sign
  Nuv: -413.0    # derive -410.1 (-0.7 %); body lift moment, includes the Munk moment

model:
  # Desired deflections are turned into gimbal commands with eq. 3.40 (roll compensation)
  # before the actuator when true (the simulator's plant, vehicle.sim.plant). Off as in the field.
  roll_compensation: false
  # Euler kinematics are singular at theta = ±90°: |cos theta| is floored at this value in
  # tan(theta) and 1/cos(theta) (≈ 89.4°), so rates stay finite and no NaN can appear.
  cos_theta_min: 0.01

duct:                      # §4.5: the duct as a ring wing
  x_m: -1.79               # lift acts here (moment arm of T5.4)
  area_eff_m2: 0.0498
  CL_alpha_prad: 5.1       # 0.5·rho·A·CLa = 130 N/(rad·(m/s)²)
  Cd0: 0.010
  oswald_e: 0.9
  aspect_ratio: 3.458
  CDc: 0.81                # crossflow drag (Hoerner): counted once, in Yvv, Nvv, Yrr, Nrr above

propeller:                 # §4.5.2: T = K_T rho n² D⁴, K_T = p1 - p2 J, J = u(1 - w)/(n D)
  x_m: -1.78
  diameter_m: 0.375
  n_max_rpm: 500.0
  wake_fraction: 0.1
  # The thesis's p1, p2 = 0.035, 0.3 give K_T < 0 at the steady advance ratio, so they are
  # recalibrated (vehicle.model.propulsion.calibrate_propeller) against this file's surge drag
  # (Xuu and the duct's Cd0) to: steady 1.5 m/s at 60 % thrust and a 10 s 10–90 % rise time
  # from rest. With purely quadratic drag the steady speed is then exactly proportional to n,
  # so 40 % -> 1.0 and 80 % -> 2.0 m/s follow (T9.3 field speeds).
  p1: 0.3856                # calibrate_propeller(): 0.38556, 0.44143 (extended)
  p2: 0.4414

actuator:                  # §7
  limit_deg: 15.0
  rate_limit_dps: 15.0
  # 1/(s²/25 + 0.3 s + 1) × (1 - (9/14)Ts + (9/50)(Ts)²)/(1 + (9/14)Ts + (9/50)(Ts)²), T = 0.3 s
  rudder: {lag_den: [0.04, 0.3, 1.0], delay_s: 0.3, allpass_a1: 0.6428571428571429, allpass_a2: 0.18}
  # 1/(0.03 s² + 0.4 s + 1) × (1 - Ts/2 + (9/40)(Ts)²)/(1 + Ts/2 + (9/40)(Ts)²), T = 0.3 s
  elevator: {lag_den: [0.03, 0.4, 1.0], delay_s: 0.3, allpass_a1: 0.5, allpass_a2: 0.225}
  rudder_zero_offset_deg: 0.0
  # Stepper position check (§9.2): a -10° excursion every 10 s, corrected after duration_s
  # (not published: 1.0 s lets the duct get there, 10° at 15°/s plus the lag of G).
  # Skipped while the command is held constant.
  position_check: {enabled: false, swing_deg: -10.0, period_s: 10.0, duration_s: 1.0}
  presets:
    # The missions' faults (§9.2): rudder true zero offset -6°, no elevator bias. The position
    # check of §11.1 is off here (-D apps.sim.position_check=true turns it on); the vehicle as
    # flown, with it on by default, is caribou_field.yaml.
    field_faults: {rudder_zero_offset_deg: -6.0, position_check: false}

linear_sets:               # T9.3 — yaw and pitch plane parameter sets (extended vehicle)
  A:            {thrust_pct: 58, U_mps: 1.5,
                 yaw:   {Yv: -570, Nv: -390, Yr: 428, Nr: -858, Ydr: 354, Ndr: -644, Yvdot: -632, Izz: 469, Nrdot: -458},
                 pitch: {Zw: -570, Mw: 390, Zq: -428, Mq: -858, Zde: -354, Mde: -644, Zwdot: -632, zcm: -0.021, Iyy: 469, Mqdot: -458}}
  B:            {thrust_pct: 58, U_mps: 1.5,
                 yaw:   {Yv: -596, Nv: -408, Yr: 438, Nr: -841, Ydr: 361, Ndr: -576, Yvdot: -632, Izz: 469, Nrdot: -458},
                 pitch: {Zw: -416, Mw: 422, Zq: -455, Mq: -984, Zde: -384, Mde: -548, Zwdot: -632, zcm: -0.021, Iyy: 469, Mqdot: -458}}
  C1_3_nominal: {thrust_pct: 58, U_mps: 1.3,
                 yaw:   {Yv: -449, Nv: -239, Yr: 266, Nr: -525, Ydr: 251, Ndr: -447, Yvdot: -632, Izz: 469, Nrdot: -458},
                 pitch: {Zw: -449, Mw: 239, Zq: -266, Mq: -525, Zde: -251, Mde: -447, Zwdot: -632, zcm: -0.021, Iyy: 469, Mqdot: -458}}
  C1_3:         {thrust_pct: 58, U_mps: 1.3,
                 yaw:   {Yv: -445, Nv: -159, Yr: 331, Nr: -520, Ydr: 264, Ndr: -513, Yvdot: -616, Izz: 548, Nrdot: -458},
                 pitch: {Zw: -450, Mw: 157, Zq: -343, Mq: -599, Zde: -270, Mde: -514, Zwdot: -652, zcm: -0.015, Iyy: 659, Mqdot: -458}}
  C1_0:         {thrust_pct: 40, U_mps: 1.0,
                 yaw:   {Yv: -368, Nv: -123, Yr: 254, Nr: -414, Ydr: 211, Ndr: -407, Yvdot: -616, Izz: 548, Nrdot: -458},
                 pitch: {Zw: -372, Mw: 122, Zq: -263, Mq: -475, Zde: -215, Mde: -408, Zwdot: -652, zcm: -0.015, Iyy: 659, Mqdot: -458}}
  C1_5:         {thrust_pct: 58, U_mps: 1.5,
                 yaw:   {Yv: -496, Nv: -183, Yr: 382, Nr: -590, Ydr: 301, Ndr: -584, Yvdot: -616, Izz: 548, Nrdot: -458},
                 pitch: {Zw: -502, Mw: 181, Zq: -396, Mq: -682, Zde: -307, Mde: -585, Zwdot: -652, zcm: -0.015, Iyy: 659, Mqdot: -458}}
  C2_0:         {thrust_pct: 80, U_mps: 2.0,
                 yaw:   {Yv: -624, Nv: -242, Yr: 510, Nr: -767, Ydr: 391, Ndr: -760, Yvdot: -616, Izz: 548, Nrdot: -458},
                 pitch: {Zw: -631, Mw: 239, Zq: -529, Mq: -888, Zde: -399, Mde: -762, Zwdot: -652, zcm: -0.015, Iyy: 659, Mqdot: -458}}

# §6.3: the values with which the published linear transfer functions are consistent.
linear_mass: {m_kg: 632, xcm_m: 0.09, Yrdot: 57.1, Nvdot: 57.1, Zqdot: -57.1, Mwdot: -57.1, g_mps2: 9.81}

gain_sets:                 # T10.1 (gains in radians; depth loop rad of pitch per metre)
  A1: {heading: {kp: 0.65, kd: 1.5, ki: 0.001, ki_limit: 0.01}, pitch: {kp: 0.8, kd: 1.9, ki: 0.0}, depth: {kp: 0.13, kd: 0.0, ki: 0.001, ki_limit: 0.004}}
  A2: {heading: {kp: 0.65, kd: 1.5, ki: 0.001, ki_limit: 0.01}, pitch: {kp: 1.3, kd: 1.9, ki: 0.0}, depth: {kp: 0.09, kd: 0.0, ki: 0.001, ki_limit: 0.004}}
  B:  {heading: {kp: 0.55, kd: 1.35, ki: 0.01, ki_limit: 0.1}, pitch: {kp: 0.55, kd: 1.2, ki: 0.0}, depth: {kp: 0.12, kd: 0.0, ki: 0.004, ki_limit: 0.05}}

# Speed loop (DESIRED_SPEED m/s -> thrust): PI on NAV_SPEED beside the propeller model of
# §4.5.2 as feed-forward; thrust fraction (0-1) per m/s, per m, integral bound (fraction).
speed_loop: {kp: 0.3, ki: 0.02, ki_limit: 0.1}

# Shared settings of the thesis missions (datasheet §9): the field vehicle with its faults,
# 58 % thrust, 4 m, heading 280° (−80°), gains A1. Missions start from this with `extends`.
vehicle: caribou_extended
gains: A1
seed: 1
clock: {mode: lockstep, tick: 0.1, warp: 10}
timeout_s: 1200
apps:
  sim:
    start_depth_m: 4.0
    start_heading_deg: 280.0
    start_thrust_pct: 58.0
    # the vehicle file's field faults (§9.2): caribou_extended, the −6° rudder zero offset;
    # caribou_field, also the periodic −10° swing (-D apps.sim.position_check=true|false)
    faults: field_faults
    noise: {rate_deg_s: 0.1, angle_deg: 0.1, depth_m: 0.01, velocity_mps: 0.005}
  heading: {}
  pitch: {}
  depth: {app_tick: 5.0}
  helm:
    required_apps: [sim, heading, pitch, depth]
    app_tick: 5.0
  logger: {app_tick: 2.0}

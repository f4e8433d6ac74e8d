variant: privileged
maps_dir: data/maps/train
max_maps: null
dt_s: 0.2
substeps: 4
max_steps: 400
goal_radius_m: 1.0
n_frames: 4
frame_stride: 1
frame_lags: []
probe_distance_m: 2.0
gradient_scale: 1.0
gradient_reference: mean
reward:
  success: 200.0
  failure: -100.0
  progress_weight: 5.0
  backward_weight: 1.0
  depth_weight: 1.0
  timeout_is_failure: true
  timeout_ends_episode: true
  depth_break_failure: null
  step_cost: 0.0
task:
  depth_limit_m: 3.0
  shore_depth_m: 0.1
  min_start_target_m: 15.0
  goals_per_map: 16
  geodesic_cell_m: 0.5
  sample_band:
  - 0.3333333333333333
  - 0.6666666666666666
  goal_seed: 0
belief:
  cell_size_m: 1.0
  lengthscale_m: 1.0
  sigma_sbes_m: 0.1
  prior_mean_m: 1.5
  prior_var: 1.0
  delta: 0.01
  extrapolation: true
  extrapolation_step_m: 1.5
  extrapolation_confidence: 0.5
  min_extrapolation_move_m: 0.05
  extrapolation_baseline_m: 0.3
plane:
  readings: 16
  lengthscale_m: 3.0
  decay: 0.85
  ridge: 0.01
  max_slope: 5.0
randomization:
  current_max_mps: 0.0
  latency_mean_s: 0.0
  latency_jitter_s: 0.0
  sbes_noise_m:
  - 0.02
  - 0.02
  sbes_dropout: 0.0
  sbes_age_max_s: 0.0
  thruster_asymmetry: 0.0
  gnss_heading: false
  compass: false
  compass_noise_deg: 0.0
  compass_bias_deg: 0.0
  compass_age_max_s: 0.0
  gnss_noise_m: 0.0
boat:
  mass_kg: 15.0
  added_mass_surge_kg: 1.5
  added_mass_sway_kg: 8.0
  inertia_z_kgm2: 1.5
  added_inertia_z_kgm2: 0.8
  damping_surge_lin: 5.0
  damping_surge_quad: 20.0
  damping_sway_lin: 15.0
  damping_sway_quad: 40.0
  damping_yaw_lin: 3.0
  damping_yaw_quad: 3.0
  thrust_forward_max_n: 12.5
  thrust_reverse_max_n: 9.0
  thruster_spacing_m: 0.5
  thruster_time_constant_s: 0.15
mixer:
  steering_gain: 1.0
  pwm_neutral_us: 1500.0
  pwm_min_us: 1100.0
  pwm_max_us: 1900.0
  pwm_deadband_us: 25.0
  slew_per_s: 0.0
gradient_model: models/gradient_lstm.npz
fast_belief: true
escape:
  stuck_s: 0.0
  move_m: 2.0
  escape_s: 20.0
  angle_deg: 45.0
chart_seeds_belief: true
route:
  enabled: false
  replan_every: 10
  plan_delay: 1
  lookahead_cells: 14
  straight_factor: 1.08
  band_low: 0.3
  band_high: 0.57
  unknown_cost: 2.0
  band_cost: 3.0
  unsafe_cost: 30.0
  unsafe_margin_m: 0.8
  shallow_m: 0.5
  known_confidence: 0.3
  clearance_m: 4.0
  clearance_cost: 8.0
  hazard_margin_m: 0.6
  min_known_ahead: 0.5

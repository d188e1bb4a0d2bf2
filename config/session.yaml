# mocart session configuration: every key, with its unit and default. Every key is optional; an unknown key, a
# value of the wrong type or out of range stops the program at start with the file, the key and what was expected.
# Use with --config on any process or tool. docs/config.md explains each key.

cart:                              # the cart as the estimator believes it to be (calibrated values go here);
                                   # the simulation's true cart is sim.cart, not this
  left_wheel_diameter_m: 0.2032    # m, default 0.2032 (8 in)
  right_wheel_diameter_m: 0.2032   # m, default 0.2032
  counts_per_rev: 4096             # encoder ticks per wheel revolution after quadrature, default 4096
  wheel_separation_m: 0.60         # m between the rear wheels' contact lines, default 0.60
  # What calibration leaves unknown about the cart (mocart-calibrate fits these; every method modelling its errors reads them):
  roll_noise_m_per_sqrt_m: 0.002   # m/sqrt(m), random rolling error of each wheel, default 0.002 (conservative)
  distance_scale_sd: 0.02          # fraction, s.d. of the distance scale error left after the diameters, default 0.02 (conservative)
  diameter_ratio_sd: 0.005         # fraction, s.d. of the wheel diameter ratio error left, default 0.005 (conservative)
  separation_sd: 0.01              # fraction, s.d. of the wheel separation's error left (the encoder heading's scale), default 0.01 (conservative)

gyro:                              # the yaw gyro as the estimator believes it to be (mocart-calibrate writes this);
                                   # the defaults are the simulated gyro's data sheet, the simulation's is sim.gyro
  scale_factor: 1.0                # true rate = scale_factor * (measured - bias), in [0.5, 2], default 1.0
  arw_rad_per_sqrt_s: 5.0e-4       # angle random walk, rad/sqrt(s), default 5.0e-4 (conservative; mocart-calibrate --still fits it)
  rate_random_walk_radps_per_sqrt_s: 4.0e-5  # bias random walk, rad/s/sqrt(s), default 4.0e-5 (conservative)
  turn_on_bias_sd_radps: 1.0e-3    # s.d. of the bias before any standstill, rad/s, default 1.0e-3
  scale_sd: 0.01                   # fraction, s.d. of the gyro scale error left after scale_factor, default 0.01 (conservative)

estimator:
  markers_method: fused            # pose for MARKERS_WORLD (and its _smoothed variant for MARKERS_WORLD_SMOOTHED):
                                   # foot | foot_raw | odom | gyro | fused, default fused
  stale_timeout_s: 0.5             # s; an input silent this long is flagged stale in every pose, default 0.5
  reorder_window_s: 0.2            # s; longest wait of a method for a lagging or lost input of its own, default 0.2
  period_margin: 0.05              # fraction; a steady stream is complete up to (1 - this) x its interval after its last message, default 0.05
  gyro_min_still_s: 1.0            # s of initial standstill needed for the gyro bias estimate, default 1.0
  inputs: [encoders, gyro, mocap]  # inputs to wait for when time-ordering, default all three
  checkpoint_interval_s: 0.2       # s of input time between checkpoints (with --checkpoint), default 0.2
  resume_max_gap_s: 30.0           # s; a restart resumes the checkpoint only if its first input is this close, default 30.0
  foot:
    left_markers: [L_HEEL, L_INSTEP, L_TOE]     # marker labels on the left foot
    right_markers: [R_HEEL, R_INSTEP, R_TOE]    # marker labels on the right foot
    stance_max_height_m: 0.05      # m above the floor; a foot whose lowest marker is higher is in swing, default 0.05
    switch_margin_m: 0.002         # m; the other foot must be this much lower to take over stance, default 0.002
    double_support_dz_m: 0.004     # m; both grounded feet within this height are both used (filter), default 0.004
    max_frame_gap_s: 0.25          # s; a longer gap between frames restarts differencing, default 0.25
    occlusion_hold_s: 0.4          # s an occluded stance foot keeps its role, default 0.4
    max_consecutive_rejects: 15    # gated measurements in a row before the filter re-acquires, default 15
    trust_after_accepted: 50       # accepted measurements before the filter may overrule the stance foot, default 50
    settle_s: 0.30                 # s after landing before a foot's speed is measured (heel-strike transient), default 0.30
    settle_stance_fraction: 0.5    # ... or this fraction of the foot's previous stance if shorter (running), default 0.5
    flight_settle_stance_fraction: 0.3  # ... this fraction instead for a foot landing after a flight phase, default 0.3
    roll_sd_gain: 1.0              # measurement s.d. added per m/s of spread of a foot's marker speeds, default 1.0
    roll_max_spread_mps: 0.15      # m/s; a foot whose markers' speeds spread more is rolling: no measurement, default 0.15
    roll_max_spread_speed_fraction: 0.1  # ... or more than this fraction of the foot's speed, if larger, default 0.1
    lift_margin_m: 0.01            # m above its planted height a foot is lifting off: no measurement, default 0.01
    init_measurements: 6           # agreeing planted measurements that start the filter (no standstill needed), default 6
    init_spread_mps: 0.25          # m/s; they agree when their s.d. is below this, default 0.25
    kalman:
      accel_noise_mps2: 1.5        # m/s^2, s.d. of the white acceleration (process noise), default 1.5
      speed_meas_noise_mps: 0.12   # m/s, s.d. of one foot speed measurement, default 0.12
      gate_sigma: 3.0              # innovation gate in standard deviations, default 3
      initial_speed_sd_mps: 0.05   # m/s, s.d. of the initial speed (cart starts still), default 0.05
  fused:                           # the fused filter's own noise figures (docs/fused.md); the gyro's and calibration's are in cart: and gyro:
    scrub_fraction: 0.05           # fraction, s.d. of the encoder heading error in turns (scrubbing), default 0.05 (conservative)
    foot_speed_noise_mps: 0.1      # m/s, s.d. of a 1 s mean of foot-referenced speeds about their bias, default 0.1
    foot_speed_bias: 0.0           # fraction, the foot speed's own scale error (heel slip: < 0), default 0 (mocart-calibrate fits it)
    foot_speed_bias_sd: 0.05       # fraction, prior s.d. of that scale error, default 0.05 (conservative)
    zupt_still_s: 0.5              # s the encoders must stand still before zero-velocity updates, default 0.5
  gate:                            # which stamps and sequence numbers may enter the time order (docs/processes.md)
    max_lead_s: 2.0                # s; a message further ahead of the newest input is held, default 2
    max_lag_s: 10.0                # s; a message further behind the newest input is held, default 10
    max_seq_jump: 1000             # messages; a larger sequence step is a new numbering (restart), default 1000
    confirm_samples: 3             # consistent messages in a row that (re)establish an input, default 3
    max_warmup_seq_step: 10        # messages; while establishing, each sequence step is 1 to this many, default 10
  limits:                          # physically plausible values; beyond them a sample is a bad value
    max_speed_mps: 10.0            # m/s, fastest wheel speed, default 10
    max_yaw_rate_radps: 20.0       # rad/s, fastest yaw rate, default 20
    max_marker_range_m: 100.0      # m from the cart origin, furthest marker, default 100
    rebase_after: 3                # agreeing implausible encoder steps in a row that re-base the counts, default 3
  vibration:                       # the cameras' common-mode shake, from stationary markers in view (docs/fiducials.md)
    enabled: true                  # remove it from the frames, MARKERS_WORLD and MARKERS_WORLD_SMOOTHED, default true
    stationary_labels: []          # labels of unsurveyed markers that stand still (every fiducial is one too), default []
    highpass_s: 0.5                # s; live, a reference's motion faster than this is vibration, default 0.5
    min_references: 1              # reference markers in view needed for an estimate, default 1
  closed_path:                     # a closed path's end error spread over it (mocart-offline; docs/closed_path.md)
    mode: auto                     # auto (SESSION_INFO closed, or detected) | closed | open, default auto
    position_sd_m: 0.02            # m, how exactly the cart is put back on its start mark, default 0.02
    heading_sd_deg: 1.0            # deg, how exactly it is turned back to its start heading, default 1.0
    heading: auto                  # auto (net turn within heading_gate_sigma of whole turns) | same | free (position only), default auto
    heading_gate_sigma: 3.0        # s.d.; auto: the net turn this close to whole turns constrains the heading, default 3
    detect_radius_m: 1.0           # m; auto without SESSION_INFO: the end this close to the start ..., default 1.0
    detect_min_distance_m: 10.0    # m; ... after this much travel, with the cart standing still, default 10
    detect_still_s: 1.0            # s; ... standing still at least this long at the end, default 1.0

fiducials:                         # markers fixed at surveyed ground positions: absolute fixes (docs/fiducials.md)
  survey_file: ""                  # CSV label,x_m,y_m,z_m in the world frame (the cart at the start); relative to this file; "" = none
  position_sd_m: 0.002             # m, s.d. of a surveyed position (survey and placement), default 0.002
  gate_sigma: 3.0                  # s.d.; a fix with a larger innovation is an outlier (counted, not used), default 3
  min_interval_s: 0.2              # s; one fix per fiducial marker at most this often, default 0.2
  use_fixes: true                  # the fused filter and its smoother take them as fixes, default true
  view_min_x_m: 0.4                # m; the cameras' view in the cart frame: nearest ahead, default 0.4
  view_max_x_m: 5.0                # m; furthest ahead, default 5.0
  view_half_width_m: 1.5           # m; |y|, default 1.5
  view_max_z_m: 2.5                # m; highest, default 2.5
  view_margin_m: 0.5               # m; a fiducial seen this far outside that view is an outlier, default 0.5
  shake_sd_m: 0.00227              # m; the cameras' shake, common to a frame's markers (0.0005 if removed), default 0.00227

lcm:
  url: ""                          # LCM URL; "" = $LCM_DEFAULT_URL or LCM's default. --lcm-url overrides.

sim:                               # the simulation (drivers with --sim, mocart-simlog); see docs/simulation.md
  cart:                            # the simulated cart as built, independent of `cart:` above (what the estimator
                                   # believes); its true geometry is this times (1 + sim.encoders.*_error)
    left_wheel_diameter_m: 0.2032  # m, default 0.2032 (8 in)
    right_wheel_diameter_m: 0.2032 # m, default 0.2032
    counts_per_rev: 4096           # encoder ticks per wheel revolution after quadrature, default 4096
    wheel_separation_m: 0.60       # m between the rear wheels' contact lines, default 0.60
  truth_rate_hz: 100               # Hz of GROUND_TRUTH, default 100
  laps: 1                          # times round a closed path (rectangle: 93 s a lap, 39 = an hour), default 1
  corner_radius_m: 1.0             # m, rounded corners of rectangles and file paths, default 1.0
  rect_long_m: 36.0                # m, long side of the corridor rectangle, default 36
  rect_short_m: 20.0               # m, short side, default 20
  motion:
    cruise_speed_mps: 1.25         # m/s on straights, default 1.25
    turn_speed_mps: 0.8            # m/s through corners, default 0.8
    accel_mps2: 0.6                # m/s^2 largest speed change, default 0.6
    still_start_s: 5.0             # s standing still before moving, default 5
    still_end_s: 2.0               # s standing still after stopping, default 2
    speed_ripple: 0.03             # fraction of speed modulated at the step frequency, default 0.03
    pause_between_legs_s: 1.0      # s still between legs (shuttle), default 1
  gait:
    lead_m: 1.6                    # m the subject's pelvis walks ahead of the cart, default 1.6
    step_length_m: 0.70            # m between foot placements, default 0.70
    step_width_m: 0.18             # m between the feet, default 0.18
    swing_clearance_m: 0.06        # m peak swing-foot lift, default 0.06
    slip_mean_m: 0.025             # m the landing foot still slides (heel-strike slip, roll-over), default 0.025
    slip_sd_m: 0.008               # m step-to-step s.d. of that slip, default 0.008
    slip_travel_m: 0.40            # m of pelvis travel over which it happens, default 0.40
    strike_vibration_m: 0.0015     # m amplitude of the heel-strike vibration, default 0.0015
    strike_vibration_hz: 25        # Hz, default 25
    strike_vibration_decay_s: 0.03 # s decay time constant, default 0.03
    pelvis_height_m: 1.0           # m, default 1.0
    swing_steps: 0.8               # step lengths of pelvis travel per swing; stance 2 - this; > 1 runs (flight), default 0.8
  encoders:
    rate_hz: 100                   # Hz latch rate, default 100
    phase_s: 0                     # s first latch after the start, 0 <= phase < 1/rate_hz, default 0
    left_diameter_error: -0.0015   # true/nominal - 1 of the left wheel, default -0.0015
    right_diameter_error: -0.0005  # true/nominal - 1 of the right wheel, default -0.0005
    separation_error: 0.005        # true/nominal - 1 of the wheel separation, default 0.005
    turn_slip_sd: 0.015            # s.d. of the fractional heading error from scrubbing in turns, default 0.015
    turn_slip_corr_rad: 1.0        # rad turned over which that error decorrelates, default 1.0
    roll_noise_m_per_sqrt_m: 0.0008  # m per sqrt(m) of random rolling error per wheel, default 0.0008
  gyro:
    rate_hz: 100                   # Hz, default 100
    phase_s: 0                     # s offset of the output instants, 0 <= phase < 1/rate_hz, default 0
    bias_radps: 0.0005             # rad/s turn-on bias (~100 deg/h), default 0.0005
    bias_sd_radps: 0.0002          # rad/s session-to-session s.d. of the bias, default 0.0002
    bias_walk_radps_per_sqrt_s: 2.5e-5   # rad/s/sqrt(s) bias random walk, default 2.5e-5
    angle_random_walk_rad_per_sqrt_s: 2.0e-4  # rad/sqrt(s), default 2e-4
    scale_error: 0.004             # output/true rate - 1, default 0.004
    temperature_start_c: 25        # deg C, default 25
    temperature_rise_c: 3          # deg C of warm-up, default 3
    temperature_tau_s: 300         # s warm-up time constant, default 300
    bias_temp_coeff_radps_per_c: 5.0e-6  # rad/s per deg C, default 5e-6
  mocap:
    rate_hz: 100                   # Hz frame rate, default 100
    phase_s: 0                     # s first frame after the start, 0 <= phase < 1/rate_hz, default 0
    extra_markers: 0               # more markers on the subject's body (BODY_01...), own random stream, default 0
    still_noise_m: 0.024e-3        # m per-marker noise with the cart still (paper: 0.024 mm), default 0.024e-3
    vibration_sd_m: 2.27e-3        # m s.d. of cart vibration while moving (paper: 2.27 mm), default 2.27e-3
    vibration_ref_speed_mps: 1.25  # m/s at which the vibration reaches its s.d., default 1.25
    vibration_corr_s: 0.02         # s correlation time of the vibration, default 0.02
    marker_dropout_per_s: 0.3      # 1/s rate of single-marker dropouts, default 0.3
    marker_dropout_mean_s: 0.08    # s mean dropout length, default 0.08
    foot_occlusion_per_s: 0.17     # 1/s rate of whole-foot occlusions, default 0.17
    foot_occlusion_mean_s: 0.10    # s mean occlusion length, default 0.10
    residual_m: 0.3e-3             # m typical reconstruction residual, default 0.3e-3
  scene:                           # markers fixed in the world (fiducials, stationary objects; docs/fiducials.md)
    markers_file: ""               # CSV label,x_m,y_m,z_m of their true positions; relative to this file; "" = none
    view_min_x_m: 0.4              # m; what the cameras see, in the cart frame: nearest ahead, default 0.4
    view_max_x_m: 5.0              # m; furthest ahead, default 5.0
    view_half_width_m: 1.5         # m; |y|, default 1.5
    view_max_z_m: 2.5              # m; highest, default 2.5

drivers:                           # real device backends, used when a driver runs without --sim (docs/devices.md)
  gyro:
    protocol: kvh_format_a         # kvh_format_a (DSP-1760/1750/1725 binary) | dsp3000 (ASCII), default kvh_format_a
    device: /dev/mocart-gyro       # serial device (a udev symlink), default /dev/mocart-gyro
    baud: 0                        # Bd; 0 = the protocol's default (921600 Format A, 38400 DSP-3000)
    rate_hz: 0                     # Hz the device outputs; 0 = default (1000 Format A, 100 DSP-3000)
    output: rate                   # Format A: what the device sends, rate | delta_angle, default rate
    units: rad                     # Format A: rad | deg, default rad
    axis: z                        # device axis that is the cart's yaw axis: x | y | z, default z
    sign: 1                        # +1, or -1 if that axis points down, default 1
    dsp3000_mode: rate             # DSP-3000 mode sent at start: rate | incremental | integrated, default rate
    zero_on_start: false           # DSP-3000: send Z at start, default false
    max_clock_drift: 1.0e-4        # rate error of the output clock (counter x period) the clock mapping allows, default 1e-4
    raw_capture: false             # publish the received bytes on RAW_GYRO, default false
  encoders:
    source: serial                 # serial (mocart encoder protocol) | linux_counter, default serial
    device: /dev/mocart-encoders   # serial device, default /dev/mocart-encoders
    baud: 115200                   # Bd, default 115200
    counter_dir: /sys/bus/counter/devices/counter0   # linux_counter: the counter in sysfs
    left_count: count0             # linux_counter: count of the left wheel, default count0
    right_count: count1            # linux_counter: count of the right wheel, default count1
    chardev: ""                    # linux_counter: /dev/counterN for events; "" = poll sysfs, default ""
    poll_hz: 100                   # linux_counter: sysfs poll rate, Hz, default 100
    left_sign: 1                   # +1 or -1 so that forward counts up, default 1
    right_sign: 1                  # default 1
    max_clock_drift: 1.0e-4        # device clock drift the clock mapping allows (100 ppm), default 1e-4
    raw_capture: false             # publish the received bytes on RAW_ENCODERS, default false
  mocap:
    source: qtm                    # qtm | c3d | trc, default qtm
    host: 127.0.0.1                # qtm: the QTM computer, default 127.0.0.1
    port: 22223                    # qtm: little-endian RT port, default 22223
    component: 3d                  # qtm: 3d | 3dres | 3dnolabels, default 3d
    file: ""                       # c3d/trc: the file replayed as a live stream
    file_speed: 1.0                # c3d/trc: replay speed factor, 0 = as fast as possible, default 1
    file_units: auto               # c3d/trc: auto (the file's) | mm | m, default auto
    rotation_rpy_deg: [0, 0, 0]    # mocap frame -> cart frame rotation (roll, pitch, yaw), deg; OpenSim Y-up: [90, 0, 0]
    translation_m: [0, 0, 0]       # mocap origin in the cart frame, m
    max_clock_drift: 1.0e-4        # QTM clock drift allowed by the clock mapping, default 1e-4
    raw_capture: false             # qtm: publish the received bytes on RAW_MOCAP, default false

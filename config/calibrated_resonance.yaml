# CALIBRATED parameter set, not Table 1: eliminator_stiffness_n_m 320002 -> 340855.1 (+6.52 %); fitted to 2nd resonance 167 rad/s at 0.3 kg feed (linear model, feed coupled vertically).
# Made from conveyor_twin.yaml by the explicit calibration (conveyor_twin.sweep.calibration): conveyor-twin calibrate --parameter eliminator_stiffness_n_m --target-rad-s 167 --feed-mass 0.3 --out config/calibrated_resonance.yaml.
# Fit: converged (brentq: converged (7 iterations)), rms relative residual 4.44e-16; the targets determine the parameters exactly (no uncertainty estimate).
# Every other value is the source file's. Use it with --params FILE (CLI) or as the nodes' parameters file.
# conveyor_twin parameters (ROS 2 parameters file). SI units; the unit is in each name.
# Doubles are written with a decimal point: rclpy refuses an integer for a double parameter.
sim_node:
  ros__parameters:
    # --- Machine: paper Table 1 and SPEC section 2
    trough_mass_kg: 28.0  # [m_r] mass of the trough m_r
    trough_inertia_kg_m2: 2.56  # [J_r] central moment of inertia of the trough J_r
    eliminator_mass_kg: 26.0  # [m_e] mass of the eliminator m_e (its mass entry m_w in eq. 4)
    eliminator_inertia_kg_m2: 0.9  # [J_e] central moment of inertia of the eliminator J_e
    eliminator_stiffness_n_m: 340855.055  # [k_tau] stiffness of the eliminator suspension k_tau [CALIBRATED; was 320002 in conveyor_twin.yaml]
    eliminator_damping_speed_product_n_per_m: 298.0  # [b_tau] b_tau * |phi1_dot|: eliminator damping b_tau = value / |phi1_dot| in N s/m (Table 1: 298/phi1)
    suspension_stiffness_x_n_m: 71040.0  # [k_x] horizontal stiffness k_x of each of the two suspension springs
    suspension_stiffness_y_n_m: 71040.0  # [k_y] vertical stiffness k_y of each of the two suspension springs
    suspension_damping_x_speed_product_n_per_m: 1582.0  # [b_x] b_x * |phi1_dot|: damping b_x = value / |phi1_dot| in N s/m per spring (Table 1: 1582/phi1)
    suspension_damping_y_speed_product_n_per_m: 1582.0  # [b_y] b_y * |phi1_dot|: damping b_y = value / |phi1_dot| in N s/m per spring (Table 1: 1582/phi1)
    damping_speed_floor_rad_s: 10.0  # floor on |phi1_dot| in the speed-dependent damping, so that start-up from rest stays finite
    spring_offset_l1_m: 0.177  # [l_1] horizontal distance l_1 of the front spring from the mass centre
    spring_offset_l2_m: 0.177  # [l_2] horizontal distance l_2 of the rear spring from the mass centre
    spring_depth_h_m: 0.0  # [h] vertical distance h of the springs below the mass centre
    vibrator1_offset_a_m: 0.231  # [a_1] horizontal position a_1 of vibrator 1's shaft
    vibrator1_height_h_m: 0.045  # [h_1] vertical position h_1 of vibrator 1's shaft
    vibrator2_offset_a_m: 0.155  # [a_2] horizontal position a_2 of vibrator 2's shaft
    vibrator2_height_h_m: 0.177  # [h_2] vertical position h_2 of vibrator 2's shaft
    unbalance_radius_1_m: 0.02  # [e_1] radius e_1 of vibrator 1's unbalance
    unbalance_radius_2_m: 0.02  # [e_2] radius e_2 of vibrator 2's unbalance
    unbalance_mass_40n_kg: 0.0415  # [m_1] unbalance mass m_1 = m_2 of the nominal 40 N excitation
    unbalance_mass_80n_kg: 0.083  # [m_2] unbalance mass m_1 = m_2 of the nominal 80 N excitation
    rotor_inertia_1_kg_m2: 0.001  # [J_1] central moment of inertia J_1 of vibrator 1's rotor
    rotor_inertia_2_kg_m2: 0.001  # [J_2] central moment of inertia J_2 of vibrator 2's rotor
    bearing_damping_1_n_m_s: 0.0009  # [b_s1] linear bearing resistance b_s1 (torque b_s1 * phi1_dot)
    bearing_damping_2_n_m_s: 0.0009  # [b_s2] linear bearing resistance b_s2 (torque b_s2 * phi2_dot)
    breakdown_torque_n_m: 5.0  # [M_ut] break-down torque M_ut of each motor (Kloss, eq. 11)
    vibration_angle_deg: 30.0  # [beta] direction beta of the vibration (and of tau) from the horizontal
    column_spacing_m: 0.35  # [d] distance d between the feed columns
    feed_surface_height_m: 0.12  # [H] height H of the trough surface above the trough mass centre
    contact_stiffness_n_m: 100000000.0  # [k_s] Hertz-Stajerman contact stiffness k (eq. 7)
    contact_exponent: 1.0  # [p] Hertz-Stajerman exponent p (eq. 7)
    restitution_coefficient: 0.13  # [R] restitution coefficient R (eq. 7)
    friction_coefficient: 0.4  # [mu] Coulomb friction coefficient mu (eq. 8)
    friction_regularisation_m_s: 0.001  # slip speed below which sgn() of eq. 8 is replaced by a linear ramp (numerical regularisation)
    gravity_m_s2: 9.81  # [g] gravitational acceleration g
    eliminator_stop_enabled: false  # model the eliminator's end stops (the real stroke is limited)
    eliminator_stroke_m: 0.012  # free stroke of the eliminator each side before the stop
    eliminator_stop_stiffness_n_m: 10000000.0  # stiffness of the eliminator's end stop
    # --- Operating point
    feed_mass_kg: 1.0  # total feed mass m, split equally over the 20 particles
    excitation_n: 40  # nominal excitation (selects the unbalance mass)
    # --- Numerics
    time_step_s: 1.0e-05  # fixed RK4 step of the machine (the paper's 1e-5 s)
    contact_substeps: 4  # RK4 sub-steps of the feed particles inside each machine step (1 with 'monolithic' = the paper's plain setting); fewer where every contact rests (next line)
    contact_steps_per_period: 30.0  # where every contact rests: the fewest sub-steps (up to contact_substeps) that hold this many per contact period 2 pi sqrt(m_n / k_s); 0 = off
    exact_free_flight: true  # multirate: in a machine step where no contact can close, move the feed by its exact free flight instead of the sub-steps (same result, fewer evaluations)
    integrator: "multirate"  # 'multirate': machine RK4 + particle sub-steps; 'monolithic': one RK4 over all 92 states
    # --- Node
    real_time_factor: 1.0  # target simulated seconds per wall second (0 = as fast as possible)
    chunk_duration_s: 0.02  # simulated time per worker-thread chunk: reaction time, burst length
    displacement_rate_hz: 1000.0  # rate (simulation time) of trough/displacement, eliminator/tau, feed/velocity
    joint_state_rate_hz: 200.0  # rate (simulation time) of joint_states
    particles_rate_hz: 200.0  # rate (simulation time) of feed/particles
    clock_rate_hz: 100.0  # rate (simulation time) of /clock
    batch_period_s: 0.1  # simulated time per batched/samples message (the twin's own nodes read it); fast-forwarding also the stretch every topic is published in at once, /clock once at its end
    diagnostics_period_s: 1.0  # wall-clock period of /diagnostics
    initial_synchronous_speed_rad_s: 0.0  # synchronous speed until the drive sends one (0 = motors unpowered)
    start_paused: false  # start paused at t = 0 until sim/resume (up --scenario sets it: its player resumes the sim once it hears it)
    supply_timeout_s: 0.5  # motors unpowered when the drive's last motor supply is older than this (simulation time)
drive_node:
  ros__parameters:
    # --- The drive (VFD) feeding both vibrator motors
    max_frequency_hz: 60.0  # maximum output frequency; also the end point of the ramp times
    min_frequency_hz: 0.0  # minimum output frequency while running (a lower reference is raised to it)
    accel_time_s: 10.0  # acceleration ramp: time from 0 Hz to max_frequency_hz
    decel_time_s: 10.0  # deceleration ramp: time from max_frequency_hz to 0 Hz
    skip_bands_hz: [11.4, 16.3]  # bands never dwelt in, [lo1, hi1, ...]; this one is the first resonance zone (36-51 rad/s synchronous with 2 pole pairs)
    pole_pairs: 2  # pole pairs of the vibrator motors: synchronous speed = 2*pi*f/pole_pairs
    breakdown_slip: 0.1  # [s_k] break-down slip: breakdown speed = (1 - s_k) * synchronous speed
    stall_trip_time_s: 5.0  # trip 'motor stalled' when the slip stays above breakdown_slip this long (0 = off)
    setpoint_timeout_s: 0.0  # setpoint watchdog: trip when no valid setpoint arrived for this long while running (0 = off)
    speed_timeout_s: 0.5  # a measured vibrator speed older than this suspends stall supervision
    # --- Node
    update_rate_hz: 100.0  # rate (node clock) of the ramp update, drive/output_frequency and drive/motor_supply
    heartbeat_period_s: 0.1  # longest interval between two drive/output_frequency and drive/motor_supply while the output holds (0 = every update)
    diagnostics_period_s: 1.0  # wall-clock period of /diagnostics
    initial_frequency_hz: 0.0  # output frequency the drive starts running at (0 = stopped until drive/start)
    # --- Modbus TCP server (register map: docs/modbus.md)
    modbus_enabled: true  # serve the drive's register map over Modbus TCP
    modbus_bind_address: "127.0.0.1"  # address the server listens on (loopback unless a PLC elsewhere needs it)
    modbus_port: 5020  # TCP port of the server; one port per twin
    modbus_timeout_s: 0.0  # communication watchdog: no request this long while running on a Modbus run command (0 = off)
    modbus_timeout_action: "ramp_to_stop"  # ramp_to_stop, or fault (trip 'communication timeout', fault code 3)
    clock_timeout_s: 2.0  # simulation time not advancing for this long (wall clock) is reported STALE
analysis_node:
  ros__parameters:
    # --- The camera (paper section 5: markers filmed at 100 Hz)
    camera_rate_hz: 100.0  # frame rate of the camera (the lab's GOM camera recorded at 100 Hz)
    camera_sampling: "nearest"  # what a frame shows: the input sample nearest to the shutter instant, or the last one at or before it
    noise_std_m: 5.0e-05  # standard deviation of the Gaussian noise added to every marker coordinate of every frame (marker-tracking uncertainty; an assumption, the paper gives none)
    noise_seed: 1  # seed of the measurement noise (-1: a fresh seed from the operating system)
    max_gap_s: 0.025  # an input stream silent for longer than this (simulation time) restarts the record: no frame is invented inside a gap
    # --- FFT of the record
    window_s: 2.0  # length of the FFT / transport window (simulation time)
    window_overlap: 0.5  # fraction by which successive windows overlap
    taper: "hann"  # taper of the FFT window (the peak is located on a Hann taper in any case)
    min_frequency_hz: 1.0  # lowest frequency searched for the dominant line (keeps drift and DC out)
    nyquist_reference_rate_hz: 1000.0  # rate at which the raw trough stream is also sampled, noise-free, to find the true vibration frequency for the Nyquist check (0: no check)
    # --- Amplitude-frequency characteristic from a ramp-down (Fig. 8)
    characteristic_bin_hz: 0.1  # width of the frequency bins of the amplitude-frequency characteristic
    characteristic_min_snr: 10.0  # a window adds a point only if its line stands this many times above the median of its spectrum
    ramp_end_hold_s: 2.0  # a ramp-down is over when the drive's output frequency has not fallen for this long (simulation time)
    standstill_frequency_hz: 0.1  # drive output frequency at or below which the drive stands still
    # --- Node
    diagnostics_period_s: 1.0  # wall-clock period of /diagnostics
    clock_timeout_s: 2.0  # simulation time not advancing for this long (wall clock) is reported STALE
viz_node:
  ros__parameters:
    # --- Outputs (see docs/rerun.md)
    rerun_mode: "auto"  # comma-separated: spawn, serve, connect[=URL], save=PATH[,overwrite], off; auto = spawn with a display, else serve
    bind_host: "127.0.0.1"  # address the serve-mode gRPC server and web viewer and a spawned viewer listen on
    serve_grpc_port: 9876  # TCP port of the serve-mode gRPC server (viewers connect here)
    serve_web_port: 9090  # TCP port of the serve-mode web viewer (open it in a browser)
    spawn_port: 9876  # TCP port the spawned native viewer listens on
    server_memory_limit: "1GiB"  # memory the serve-mode gRPC server may use to buffer the recording for late viewers
    sim_node_name: "sim_node"  # node whose parameters give the machine geometry and feed_mass_kg
    # --- Inputs
    fast_topics: false  # read the 1000 Hz topics (trough/displacement, eliminator/tau, feed/velocity); false: joint_states and feed/particles (200 Hz), a third of the messages
    queue_depth: 100  # history depth of the best-effort subscriptions (must hold one burst of the sim)
    # --- Logging rates (simulation time)
    series_rate_hz: 250.0  # trough x/z, tau, feed velocity, vibrator speeds
    schematic_rate_hz: 50.0  # animated machine schematic
    held_rate_hz: 10.0  # repetition of slowly changing values (drive, synchronous speed, feed mass, real-time factor)
    analysis_rate_hz: 5.0  # highest rate of the spectrum and characteristic charts
    status_rate_hz: 2.0  # status text
    flush_period_s: 0.2  # wall-clock period at which buffered samples are sent to Rerun while a viewer watches (spawn, serve, connect)
    file_flush_period_s: 2.0  # the same when every output is a file (save=): fewer, larger chunks keep the file sink's memory and the file small
    velocity_average_window_s: 1.0  # window of the moving average of the instantaneous feed velocity
    # --- Look
    displacement_magnification: 20.0  # factor on the vibration displacements in the schematic (shown on screen)
    trough_length_m: 0.0  # drawn trough length, feed wrapped over it; 0 = five column spacings
    fast_plot_window_s: 0.5  # time window of the trough and tau plots in the default layout
    trend_plot_window_s: 30.0  # time window of the trend plots in the default layout

name: start-up from rest
description: >-
  The machine at rest (unbalances hanging down, motors unpowered, drive stopped) with 1 kg of
  feed. The drive is started towards the self-attuning plateau (162.1 rad/s synchronous, 161.8
  rad/s vibrator speed): it ramps at 6 Hz/s, crosses the skip band over the first resonance
  zone (11.4-16.3 Hz) in 0.8 s, and reaches its reference after 8.6 s. The vibrators then pull
  their phases together until the resultant force acts along the 30 deg vibration direction.
start:
  feed_mass_kg: 1.0
  excitation_n: 40
duration_s: 22
events:
  - {at_s: 0, setpoint_rad_s: 162.1, drive: start}
  - at_s: 12
    name: pull_in
    wait: {synchronised: true, force_direction_deg: {min: 25.0, max: 35.0}}
    timeout_s: 200
phases:
  - {name: skip_band, from_s: 1.5, to_s: 3.5}
  - {name: at_speed, from_s: 10, to_s: 12}
  - {name: working, from_s: 12, to_s: 22}
expect:
  # the first resonance is crossed, not dwelt in: the trough moves far less than at the plateau
  - {phase: skip_band, trough_peak_m: {max: 0.002}}
  # the motors follow the drive: at the reference 162.1 rad/s less a slip of some 0.2 rad/s
  - {phase: at_speed, speed_rad_s: {min: 161.5, max: 162.1}, drive_output_hz: {min: 51.5, max: 51.7}}
  # pull-in from 60 deg off (hanging unbalances: force vertical) with the lock's time constant of
  # ~15 s at 162 rad/s (README, benchmarks/phase_lock.py): some 40 s, a few time constants
  - {wait: pull_in, met: true, waited_s: {min: 15.0, max: 150.0}}
  - phase: working
    synchronised: true
    trough_direction_deg: {min: 27.0, max: 32.0}
    speed_rad_s: {min: 161.5, max: 162.1}
    transport_velocity_m_s: {min: 0.25, max: 0.55}

name: dosing by the Frahm stop
description: >-
  At the working point (162.1 rad/s synchronous, 1 kg), the drive is lowered to the Frahm
  frequency sqrt(k_tau/m_e) = 110.94 rad/s (111.05 rad/s synchronous less the slip): the
  eliminator takes up the excitation, the trough stands still and the feed stops, with the
  motors still running. Raised again, the machine conveys as before.
start:
  synchronous_speed_rad_s: 162.1
  feed_mass_kg: 1.0
  excitation_n: 40
duration_s: 60
events:
  - {at_s: 10, setpoint_rad_s: 111.05}
  - {at_s: 30, setpoint_rad_s: 162.1}
phases:
  - {name: conveying, from_s: 5, to_s: 10}
  - {name: stopped, from_s: 22, to_s: 30}
  - {name: restarted, from_s: 50, to_s: 60}
expect:
  - {phase: conveying, transport_velocity_m_s: {min: 0.25, max: 0.55}}
  # the Frahm absorber: the trough nearly still (1e-7 m steady, README), tau takes the force
  # 2 m e w^2 / k_tau = 2 * 0.0415 * 0.02 * 110.94^2 / 320002 = 64 um
  - phase: stopped
    speed_rad_s: {min: 110.5, max: 111.2}
    transport_velocity_m_s: {min: -0.01, max: 0.01}
    trough_amplitude_m: {max: 0.00005}
    tau_amplitude_m: {min: 0.00004, max: 0.00009}
  - {phase: restarted, transport_velocity_m_s: {min: 0.25, max: 0.55}, synchronised: true}

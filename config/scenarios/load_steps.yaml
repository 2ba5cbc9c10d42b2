name: self-attuning load steps
description: >-
  Pre-synchronised at the twin's self-attuning plateau (162.1 rad/s synchronous, 161.8 rad/s
  vibrator speed, 40 N), the feed is stepped 0.3 -> 1 -> 2 -> 3 kg. More feed damps the trough but
  also pulls the second resonance down towards the working point, so the transport velocity stays
  nearly constant (README: steady states meet at 161.9 rad/s, spread 13 % over 0.3-3 kg); each phase
  starts 10 s (some 3 time constants of the eliminator mode) after its step.
start:
  synchronous_speed_rad_s: 162.1
  feed_mass_kg: 0.3
  excitation_n: 40
duration_s: 60
events:
  - {at_s: 15, feed_mass_kg: 1.0}
  - {at_s: 30, feed_mass_kg: 2.0}
  - {at_s: 45, feed_mass_kg: 3.0}
phases:
  - {name: light_0.3kg, from_s: 10, to_s: 15}
  - {name: 1kg, from_s: 25, to_s: 30}
  - {name: 2kg, from_s: 40, to_s: 45}
  - {name: 3kg, from_s: 55, to_s: 60}
expect:
  # The README's plateau: 0.39 m/s at a vibrator speed of 161.9 rad/s, spread 0.05 m/s over
  # 0.3-3 kg. Here the motors slip 0.28 rad/s, so the speed is 161.80-161.83 rad/s, on a slope of
  # about 1 m/s per rad/s (steady_40N.md: 0.20 -> 0.91 m/s from 161.73 to 162.64 at 1 kg): some
  # 0.08 m/s lower, 0.26-0.36 m/s; the band adds the transient after each step and the chaotic
  # scatter of the heavier feed.
  - {phase: light_0.3kg, transport_velocity_m_s: {min: 0.25, max: 0.5}, synchronised: true}
  - {phase: 1kg, transport_velocity_m_s: {min: 0.25, max: 0.5}, synchronised: true}
  - {phase: 2kg, transport_velocity_m_s: {min: 0.25, max: 0.5}, synchronised: true}
  - {phase: 3kg, transport_velocity_m_s: {min: 0.25, max: 0.5}, synchronised: true}
  - {phase: 3kg, trough_direction_deg: {min: 27.0, max: 32.0}}

name: self-attuning load steps
description: >-
  Pre-synchronised at the twin's self-attuning plateau (162.1 rad/s synchronous, about 161.9 rad/s
  vibrator speed, 40 N), the feed is stepped 0.3 -> 1 -> 2 -> 3 kg. More feed damps the trough but
  also pulls the second resonance down towards the working point, so the transport velocity stays
  near 0.39 m/s (README: steady states at 161.9 rad/s, spread 13 % over 0.3-3 kg); the bands are
  that plateau +-25 %, each phase 10 s (some 3 time constants of the eliminator mode) after its step.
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
  - {phase: light_0.3kg, transport_velocity_m_s: {min: 0.29, max: 0.49}, synchronised: true}
  - {phase: 1kg, transport_velocity_m_s: {min: 0.29, max: 0.49}, synchronised: true}
  - {phase: 2kg, transport_velocity_m_s: {min: 0.29, max: 0.49}, synchronised: true}
  - {phase: 3kg, transport_velocity_m_s: {min: 0.29, max: 0.49}, synchronised: true}
  - {phase: 3kg, trough_direction_deg: {min: 27.0, max: 32.0}}

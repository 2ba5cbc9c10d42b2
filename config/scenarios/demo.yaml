name: demo - self-attuning conveyor
description: >-
  What ./run-twin plays: the conveyor pre-synchronised at its self-attuning plateau (162.1 rad/s
  synchronous, 40 N) with 0.3 kg, then load steps to 1, 2 and 3 kg and back to 1 kg; the
  transport velocity stays near 0.35-0.4 m/s throughout. Afterwards the twin keeps running at
  1 kg and is driven as usual (conveyor-twin set-frequency, set-feed-mass, stop, ...).
start:
  synchronous_speed_rad_s: 162.1
  feed_mass_kg: 0.3
  excitation_n: 40
duration_s: 80
events:
  - {at_s: 20, feed_mass_kg: 1.0}
  - {at_s: 40, feed_mass_kg: 2.0}
  - {at_s: 60, feed_mass_kg: 3.0}
  - {at_s: 75, feed_mass_kg: 1.0}
phases:
  - {name: 0.3kg, from_s: 10, to_s: 20}
  - {name: 1kg, from_s: 30, to_s: 40}
  - {name: 2kg, from_s: 50, to_s: 60}
  - {name: 3kg, from_s: 70, to_s: 75}
expect:
  # The README's plateau: 0.39 m/s at a vibrator speed of 161.9 rad/s, spread 0.05 m/s over
  # 0.3-3 kg. Here the motors slip 0.28 rad/s, so the speed is 161.80-161.83 rad/s, on a slope of
  # about 1 m/s per rad/s (steady_40N.md: 0.20 -> 0.91 m/s from 161.73 to 162.64 at 1 kg): some
  # 0.08 m/s lower, 0.26-0.36 m/s; the band adds the transient after each step and the chaotic
  # scatter of the heavier feed.
  - {phase: 0.3kg, transport_velocity_m_s: {min: 0.25, max: 0.5}}
  - {phase: 1kg, transport_velocity_m_s: {min: 0.25, max: 0.5}}
  - {phase: 2kg, transport_velocity_m_s: {min: 0.25, max: 0.5}}
  - {phase: 3kg, transport_velocity_m_s: {min: 0.25, max: 0.5}}

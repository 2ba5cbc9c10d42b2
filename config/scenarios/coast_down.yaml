name: coast-down through the resonance
description: >-
  Near the top of the second resonance (162.6 rad/s synchronous, 0.3 kg, 40 N) with the
  eliminator's end stops on: without them tau would swing 16 mm (README), the stop holds the
  stroke near its 12 mm. The drive is then stopped: it ramps down at 6 Hz/s through the working
  range and the first resonance zone to standstill, and the motors, unpowered, run out.
parameters:
  sim_node: {eliminator_stop_enabled: true}
start:
  synchronous_speed_rad_s: 162.6
  feed_mass_kg: 0.3
  excitation_n: 40
duration_s: 30
events:
  - {at_s: 15, drive: stop}
phases:
  - {name: against_the_stop, from_s: 10, to_s: 15}
  # 51.75 Hz down at 6 Hz/s: the first resonance zone (16.3-11.4 Hz) at 20.9-21.7 s, 0 Hz at 23.6 s
  - {name: first_resonance, from_s: 20.5, to_s: 23.6}
  - {name: standstill, from_s: 27, to_s: 30}
expect:
  # the stroke reaches the stop and is held near it (stop stiffness 1e7 N/m: little overtravel)
  - {phase: against_the_stop, tau_peak_m: {min: 0.0115, max: 0.013}}
  # ramping down through the first resonance zone (36-51 rad/s) the trough stays far below its
  # working amplitude: the passage takes 0.8 s, a few periods of a zone damped to some 1 %
  - {phase: first_resonance, trough_peak_m: {max: 0.002}}
  - {phase: standstill, drive_output_hz: {max: 0.0}, speed_rad_s: {max: 5.0}}

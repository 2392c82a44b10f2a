# Narrow low-friction tapes and a high-friction rubber patch (affordance.station.profiles).
name: rubber_tape_box
mass_kg: 0.2
size_m: [0.30, 0.05, 0.08]
mu_static: 0.75
mu_kinetic: 0.56
features:
  - {kind: strip, x_min_m: -0.035, x_max_m: -0.023, mu_static: 0.3, kinetic_ratio: 0.75}
  - {kind: strip, x_min_m: 0.01, x_max_m: 0.05, mu_static: 1.3, kinetic_ratio: 0.8}
  - {kind: strip, x_min_m: 0.08, x_max_m: 0.092, mu_static: 0.3, kinetic_ratio: 0.75}
description: "Cardboard box (mu_s 0.75) with two 12 mm strips of tape (mu_s 0.3) at -0.035 <= x_O < -0.023 m and 0.08 <= x_O < 0.092 m and a 40 mm rubber grip pad (mu_s 1.3) at 0.01 <= x_O < 0.05 m: where the rubber is under the pads, a 25 N grasp holds more than the sliding procedure's first load."

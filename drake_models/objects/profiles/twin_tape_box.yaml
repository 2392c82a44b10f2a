# Two narrow tapes close together (affordance.station.profiles).
name: twin_tape_box
mass_kg: 0.15
size_m: [0.30, 0.05, 0.08]
mu_static: 0.8
mu_kinetic: 0.6
features:
  - {kind: strip, x_min_m: 0.01, x_max_m: 0.02, mu_static: 0.35, kinetic_ratio: 0.75}
  - {kind: strip, x_min_m: 0.032, x_max_m: 0.042, mu_static: 0.35, kinetic_ratio: 0.75}
description: "Cardboard box (mu_s 0.8) sealed with two 10 mm strips of packing tape (mu_s 0.35) 12 mm apart at 0.01 <= x_O < 0.02 m and 0.032 <= x_O < 0.042 m: two features closer than the pads' patch diameter."

# A staircase of three coatings (affordance.station.profiles).
name: stair_box
mass_kg: 0.25
size_m: [0.30, 0.05, 0.08]
mu_static: 0.85
mu_kinetic: 0.64
kinetic_ratio: 0.75
features:
  - {kind: strip, x_min_m: -0.01, x_max_m: 0.05, mu_static: 0.65}
  - {kind: strip, x_min_m: 0.05, x_max_m: 0.15, mu_static: 0.45}
description: "A box wrapped in three materials one after another along x_O: rough paper (mu_s 0.85) up to x_O = -0.01 m, printed card (0.65) up to 0.05 m, glossy film (0.45) beyond: two friction steps with sharp edges."

# A linear friction ramp: a coating worn smooth towards one end (affordance.station.profiles).
name: ramp_box
mass_kg: 0.2
size_m: [0.30, 0.05, 0.08]
mu_static: 0.5
mu_kinetic: 0.375
kinetic_ratio: 0.75
resolution_m: 0.005
features:
  - {kind: ramp, x_min_m: -0.15, x_max_m: 0.15, mu_start: 0.5, mu_end: 0.95}
description: "A box whose rubbery coating is worn smooth towards one end: mu_s rises linearly from 0.5 at x_O = -0.15 m to 0.95 at +0.15 m (laid down in 5 mm strips)."

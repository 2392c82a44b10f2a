# Friction that rises along the box, with a 20 mm sticker across it: the object a new user
# brought in issue 15 (affordance.station.profiles).
name: sticker_ramp_box
mass_kg: 0.2
size_m: [0.30, 0.05, 0.08]
mu_static: 0.7
mu_kinetic: 0.525
kinetic_ratio: 0.75
resolution_m: 0.005
features:
  - {kind: ramp, x_min_m: -0.15, x_max_m: 0.15, mu_start: 0.55, mu_end: 0.9}
  - {kind: strip, x_min_m: 0.04, x_max_m: 0.06, mu_static: 0.3}
description: "A box whose coated faces grip harder along x_O (mu_s 0.55 at x_O = -0.15 m rising linearly to 0.9 at +0.15 m, laid down in 5 mm strips), with a 20 mm low-friction sticker (mu_s 0.3) across it at 0.04 <= x_O < 0.06 m."

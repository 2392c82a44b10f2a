# A sharp narrow strip: a 15 mm glossy sticker across both grasp faces of a cardboard box
# (affordance.station.profiles).
name: strip_box
mass_kg: 0.2
size_m: [0.30, 0.05, 0.08]
mu_static: 0.8
mu_kinetic: 0.6
features:
  - {kind: strip, x_min_m: 0.02, x_max_m: 0.035, mu_static: 0.35, kinetic_ratio: 0.75}
description: "Cardboard box (mu_s 0.8) with a 15 mm glossy sticker (mu_s 0.35) across both grasp faces at 0.02 <= x_O < 0.035 m: a friction step down and up again with sharp edges, narrower than three pad patches."

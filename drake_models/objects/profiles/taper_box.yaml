# A box whose thickness varies along its length (affordance.station.profiles).
name: taper_box
mass_kg: 0.25
size_m: [0.30, 0.05, 0.08]
mu_static: 0.7
mu_kinetic: 0.525
thickness_x_m: [-0.15, 0.15]
thickness_m: [0.05, 0.044]
description: "A tapered carton (mu_s 0.7): 50 mm thick at x_O = -0.15 m narrowing linearly to 44 mm at +0.15 m, so each grasp face is tilted by 0.57 deg against x_O."

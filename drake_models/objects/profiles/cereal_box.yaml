# A cereal box ([Vina] Fig. 6): affordance.station.profiles.
name: cereal_box
mass_kg: 0.35
size_m: [0.20, 0.07, 0.28]
mu_static: 0.6
mu_kinetic: 0.45
color: [0.9, 0.8, 0.2, 1.0]
description: "A cereal box ([Vina] Fig. 6): printed cardboard, uniform friction."

# Friction profile of the control case (affordance.station.profiles; regenerate the model
# with `python -m affordance.station.modelgen`).
name: uniform_box
mass_kg: 0.3
size_m: [0.30, 0.05, 0.08]
mu_static: 0.8
mu_kinetic: 0.6
color: [0.8, 0.3, 0.3, 1.0]
description: "Control case: one rigid box, uniform friction; f_slip does not depend on the grasp position."

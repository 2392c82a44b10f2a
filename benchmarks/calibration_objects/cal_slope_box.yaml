# A calibration reference (benchmarks/calibrate_extraction.py), not a test object: friction
# falling along the whole length, laid down in 5 mm strips.
name: cal_slope_box
mass_kg: 0.25
size_m: [0.30, 0.05, 0.08]
mu_static: 0.6
mu_kinetic: 0.45
kinetic_ratio: 0.75
resolution_m: 0.005
features:
  - {kind: ramp, x_min_m: -0.15, x_max_m: 0.15, mu_start: 0.9, mu_end: 0.55}
description: "Calibration reference: mu_s falling linearly from 0.9 at x_O = -0.15 m to 0.55 at +0.15 m (5 mm strips)."

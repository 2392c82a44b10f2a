# A calibration reference (benchmarks/calibrate_extraction.py), not a test object: a worn
# patch and a sticky residue on a plain face, so the extraction's error is measured where the
# friction changes under the pads, not only on a uniform face.
name: cal_wave_box
mass_kg: 0.15
size_m: [0.30, 0.05, 0.08]
mu_static: 0.7
mu_kinetic: 0.525
kinetic_ratio: 0.75
features:
  - {kind: gaussian, centre_m: -0.03, sd_m: 0.015, depth: 0.3, half_width_sd: 2.5, strips: 11}
  - {kind: gaussian, centre_m: 0.07, sd_m: 0.015, depth: -0.2, half_width_sd: 2.5, strips: 11}
description: "Calibration reference: mu_s 0.7 with a worn dip (-0.3, sd 15 mm) at x_O = -0.03 m and a sticky bump (+0.2, sd 15 mm) at 0.07 m."

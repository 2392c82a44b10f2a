# The smooth dip: a sprayed varnish band (affordance.station.profiles).
name: label_box
mass_kg: 0.1
size_m: [0.30, 0.05, 0.08]
mu_static: 0.8
mu_kinetic: 0.6
features:
  - kind: gaussian
    centre_m: 0.035
    sd_m: 0.02
    depth: 0.5
    half_width_sd: 2.5
    strips: 13
    kinetic_ratio: 0.75
description: 'Cardboard box (mu_s 0.8) with a sprayed glossy varnish band across its grasp faces: the coat is thickest at x_O = 0.035 m and thins out like a spray deposit, mu_s(x) = 0.8 - 0.5 exp(-(x - 0.035)^2 / (2 (0.02 m)^2)), laid down as 13 strips of 7.7 mm over -0.015 <= x_O < 0.085 m, each with the profile''s mean coefficient.  The pads'' contact patch (radius 5-7 mm at 10-25 N) averages neighbouring strips, so f_slip and tau_slip dip smoothly and nonlinearly with the grasp position ([Vina] Figs. 10-11) on a scale (sd 20 mm) that 14 / 10 poses over [-0.045, 0.12] m resolve.  Each strip is an open surface mesh (both grasp faces); the core box is 5 mm recessed under them.'

# A regulation run for `affordance regulate --config docs/examples/regulate_load_mass.yaml`:
# scenario (a), the increasing load (mass stepwise to 3x) on the uniform box, held by
# slipping avoidance as published ([Costanzo] Eqs. 12-14: no peak hold, no observer filter).
# It reproduces the row "slip_avoidance, mass" of docs/REGULATION.md's matrix (table
# regulation-load).  The fields: affordance/regulation/runs.py and the scenario's and the
# controller's configs (every field left out keeps its default).
scenario:
  kind: increasing_load
  object_name: uniform_box
  variant: mass
  mass_factor_max: 3.0
  noise: true
  seed: 0
controller:
  kind: slip_avoidance
  alpha_s: 1.1

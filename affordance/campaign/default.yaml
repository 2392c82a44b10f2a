# The default campaign: adaptive (the robot chooses its grasp poses; issue 15).
#
# Round 0 grids the poses the object affords the left hand beside the holding right gripper
# (affordance.campaign.design.reachable_pose_range), with replicate episodes that measure
# the extraction noise; each later round fits the GPs and runs the poses where a label's edge
# is unresolved or the latent band is widest (affordance.pipeline.acquisition), until the
# band is below target_band everywhere or the budget of training episodes is spent; then the
# test pushes, half where the model is least sure.  [Vina]'s fixed design (14 sliding,
# 10 pushing, 10 rotating, 10 test pushes) is affordance/campaign/paper.yaml
# (affordance run --design paper).
#
# Run it:    affordance run            (or: affordance campaign --out data/campaign)
# Dry run:   affordance run --dry-run
# Fields:    affordance/campaign/config.py (AdaptiveConfig).
#
# This file is the one default campaign (package data, affordance.campaign.default_campaign());
# copy it for your own designs or objects.
seed: 0
# The box with a sprayed glossy varnish band across its grasp faces (mu_s 0.8 -> 0.31 at
# x_O = 0.035 m); uniform_box is the control case; `affordance object list` shows the suite;
# a path to your own model's .sdf or sidecar .yaml works too (docs/OBJECTS.md).
object: label_box
grip_force_N: 25.0
workers: 0                 # 0: one process per core
adaptive:
  initial: {sliding: 6, pushing: 5, rotating: 4}     # round 0's grid per procedure
  replicates: {sliding: 2, pushing: 2, rotating: 1}  # repeats of grid poses (noise)
  batch_size: 4              # episodes per round (spread over the workers)
  max_training_episodes: 50  # budget ([Vina]'s fixed design uses 34)
  target_band: 0.03          # resolved: 2 sigma / signal below this at every pose (floor aside)
  test_pushes: 8
  uncertain_share: 0.5       # test pushes where the model is least sure; the rest random

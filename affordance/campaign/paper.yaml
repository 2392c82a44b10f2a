# [Vina]'s fixed design (Sec. V-A/B): 14 sliding, 10 pushing and 10 rotating grasp poses
# along ^O x_H on a grid, plus 10 test pushes at other poses.  The default campaign is
# adaptive (default.yaml); this one reproduces the paper's figures.
#
# Run it:    affordance run --design paper
#            (affordance.campaign.paper_campaign(); the file is package data)
# Fields:    affordance/campaign/config.py (designs may be N-D: pose_y_m, pose_angle_rad,
#            grip_force_N as ranges or lists; layout grid | random | list).
seed: 0
# The box with a sprayed glossy varnish band across its grasp faces (mu_s 0.8 -> 0.31 at
# x_O = 0.035 m, a Gaussian profile of sd 20 mm): f_slip and tau_slip dip smoothly along
# x_O on a scale these poses resolve.  uniform_box is the control case; a path to your own
# model's .sdf or sidecar .yaml works too (docs/OBJECTS.md).
object: label_box
grip_force_N: 25.0
workers: 0                 # 0: one process per core
designs:
  # The right gripper holds the object near x_O = -0.11 m; the left hand's poses stay clear.
  - procedure: sliding
    count: 14
    layout: grid
    pose_x_m: [-0.045, 0.12]
  - procedure: pushing
    count: 10
    layout: grid
    pose_x_m: [-0.045, 0.12]
  - procedure: rotating
    count: 10
    layout: grid
    pose_x_m: [-0.045, 0.12]
  # Test pushes: about half (seeded) torque pushes, half force pushes through the grasp
  # (affordance/procedures/test_push.py), so both bounds are tested.
  - procedure: test_push
    count: 10
    layout: random           # seeded Latin hypercube
    pose_x_m: [-0.045, 0.12]
    avoid_training: true     # at least a third of the training spacing from every training pose

# The left hand (the one we train for) on the left arm's flange: level-1 pad meshes (SpherePad.fast()).
directives:
- add_model:
    name: hand_left
    file: package://affordance_models/hands/two_finger_hand_fast.sdf
    default_joint_positions:
      finger_a_joint: [0.04]
      finger_b_joint: [0.04]
- add_weld:
    parent: iiwa_left::flange
    child: hand_left::ft_sensor_body

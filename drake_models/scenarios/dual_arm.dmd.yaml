# The dual-arm upper body of [Vina] Fig. 1: a torso, two 7-DOF arms, a WSG-50-like gripper
# on the right and a table in front.  Add the left hand with left_hand.dmd.yaml (or
# left_hand_fast.dmd.yaml: coarser pad meshes, about half the contact cost).
# Each hand model's `ft_sensor_body` is welded to the arm's flange; inside the hand the weld
# `ft_sensor_weld` (sensor body -> palm) is the wrist F/T sensor, frame `ft_sensor` (S).
directives:
- add_model:
    name: torso
    file: package://affordance_models/torso/torso.sdf
- add_weld:
    parent: world
    child: torso::torso
- add_model:
    name: iiwa_left
    file: package://affordance_models/arm/arm7.sdf
    default_joint_positions:
      joint1: [0.0]
      joint2: [0.6]
      joint3: [0.0]
      joint4: [-1.4]
      joint5: [0.0]
      joint6: [1.1]
      joint7: [0.0]
- add_weld:
    parent: torso::left_mount
    child: iiwa_left::link0
- add_model:
    name: iiwa_right
    file: package://affordance_models/arm/arm7.sdf
    default_joint_positions:
      joint1: [0.0]
      joint2: [0.6]
      joint3: [0.0]
      joint4: [-1.4]
      joint5: [0.0]
      joint6: [1.1]
      joint7: [0.0]
- add_weld:
    parent: torso::right_mount
    child: iiwa_right::link0
- add_model:
    name: wsg_right
    file: package://affordance_models/hands/wsg_gripper.sdf
    default_joint_positions:
      finger_a_joint: [0.05]
      finger_b_joint: [0.05]
- add_weld:
    parent: iiwa_right::flange
    child: wsg_right::ft_sensor_body
- add_model:
    name: table
    file: package://affordance_models/objects/table.sdf
- add_weld:
    parent: world
    child: table::body
    X_PC:
      translation: [0.75, 0.0, 0.75]

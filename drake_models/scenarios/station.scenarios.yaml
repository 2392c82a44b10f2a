# Scenarios of the dual-arm station (load with affordance.station.load_scenario(path,
# scenario_name=...)).  Fields: affordance.station.scenario.Scenario.  Unlisted fields keep
# their defaults: plant time step 1/650 s, hydroelastic_with_fallback, lagged; sides `left`
# (iiwa_left + hand_left) and `right` (iiwa_right + wsg_right) with 650 Hz wrist sensors.
#
# The held object: O at X_WO with x_O along the world y axis (length left-right), grasp faces
# +-y_O facing the robot and away from it.  Grasps are top-down: H in O at
# (x, 0, height/2 - 0.02) with rpy [180, 0, 90] deg, i.e. x_H = +y_O (grasp axis, world -x),
# y_H = +x_O (along the object, world +y), z_H = -z_O (fingers pointing down).

_base: &base
  directives:
  - add_directives:
      file: package://affordance_models/scenarios/dual_arm.dmd.yaml
  - add_directives:
      file: package://affordance_models/scenarios/left_hand.dmd.yaml

# Arms in their ready pose, no object.
empty:
  <<: *base

# The control object held by the right gripper near its right end, the left hand open
# around it at ^O x_H = 0.05 m.
uniform_box:
  <<: *base
  object:
    name: uniform_box
    X_WO:
      translation: [0.55, 0.0, 1.1]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
  sides:
    left:
      grasp:
        X_OH:
          translation: [0.05, 0.0, 0.02]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }
    right:
      grasp:
        X_OH:
          translation: [-0.10, 0.0, 0.02]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }

# The object whose friction varies along x_O (glossy label at 0 <= x_O < 0.06 m).
label_box:
  <<: *base
  object:
    name: label_box
    X_WO:
      translation: [0.55, 0.0, 1.1]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
  sides:
    left:
      grasp:
        X_OH:
          translation: [0.03, 0.0, 0.02]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }
    right:
      grasp:
        X_OH:
          translation: [-0.11, 0.0, 0.02]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }

# The same with the fast left hand (level-1 pad meshes, SpherePad.fast()): about half the
# contact cost per step, torsional limits right only on average over grip forces.
label_box_fast:
  <<: *base
  directives:
  - add_directives:
      file: package://affordance_models/scenarios/dual_arm.dmd.yaml
  - add_directives:
      file: package://affordance_models/scenarios/left_hand_fast.dmd.yaml
  object:
    name: label_box
    X_WO:
      translation: [0.55, 0.0, 1.1]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
  sides:
    left:
      grasp:
        X_OH:
          translation: [0.03, 0.0, 0.02]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }
    right:
      grasp:
        X_OH:
          translation: [-0.11, 0.0, 0.02]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }

# The cereal box of [Vina] Fig. 6, held near its top edge.
cereal_box:
  <<: *base
  object:
    name: cereal_box
    X_WO:
      translation: [0.55, 0.0, 1.05]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
  sides:
    left:
      grasp:
        X_OH:
          translation: [0.04, 0.0, 0.12]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }
    right:
      grasp:
        X_OH:
          translation: [-0.06, 0.0, 0.12]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }

# Pouring ([Vina] Fig. 6): the cereal box in the left hand above a bowl on the table.
pouring:
  directives:
  - add_directives:
      file: package://affordance_models/scenarios/dual_arm.dmd.yaml
  - add_directives:
      file: package://affordance_models/scenarios/left_hand.dmd.yaml
  - add_model:
      name: bowl
      file: package://affordance_models/objects/bowl.sdf
  - add_weld:
      parent: table::body
      child: bowl::body
      X_PC:
        translation: [-0.2, 0.12, 0.0]
  object:
    name: cereal_box
    X_WO:
      translation: [0.55, 0.12, 1.0]
      rotation: !Rpy { deg: [0.0, 0.0, 90.0] }
  sides:
    left:
      grasp:
        X_OH:
          translation: [0.0, 0.0, 0.12]
          rotation: !Rpy { deg: [180.0, 0.0, 90.0] }

# The quick lift's controller presets (affordance.regulation.lift.lift_controller): the
# controllers listed run with these settings, the others as published.  Read by the typed
# configuration loader (affordance._config) into affordance.regulation.controller_specs;
# the measurements behind each setting: docs/experiments/regulation_tuning.md.
slip_avoidance:
  kind: slip_avoidance
  release_time_constant_s: 0.05    # peak hold: the measured load drops when the grasp slides
  observer_filter_s: 0.01          # the observer differentiates the torque's noise
  static_filter_s: 0.01            # a hold of the unfiltered term keeps the noise's envelope
  noise:                           # the hold's gate (its noise std follow the lever filter)
    hold_sigmas: 0.0
    transient_sigmas: 3.0
    transient_hold_s: 0.1
slip_avoidance_ukf:                # the same, less the observer filter (the UKF's noise model)
  kind: slip_avoidance_ukf
  release_time_constant_s: 0.05
  static_filter_s: 0.01
  noise:
    hold_sigmas: 0.0
    transient_sigmas: 3.0
    transient_hold_s: 0.1
gsm_pi:
  kind: gsm_pi
  grip: command                    # the servo's grip estimate jumps while the fingers move

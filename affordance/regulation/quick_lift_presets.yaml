# The quick lift's controller presets (affordance.regulation.lift.lift_controller): the
# controllers listed run with these settings, the others as published.  Read by the typed
# configuration loader (affordance._config) into affordance.regulation.controller_specs;
# the measurements behind each setting: docs/experiments/regulation_tuning.md.
slip_avoidance:
  kind: slip_avoidance
  observer_filter_s: 0.01          # the observer differentiates the torque's noise
  hold:                            # peak hold: the measured load drops when the grasp slides
    release_time_constant_s: 0.05
    static_filter_s: 0.01          # a hold of the unfiltered term keeps the noise's envelope
    gate: {sigmas: 3.0, hold_s: 0.1}   # ... but the low-passed one lags a moving load
    noise_sigmas: 0.0              # no noise allowance (its noise std follow the lever filter)
slip_avoidance_ukf:                # the same, less the observer filter (the UKF's noise model)
  kind: slip_avoidance_ukf
  hold:
    release_time_constant_s: 0.05
    static_filter_s: 0.01
    gate: {sigmas: 3.0, hold_s: 0.1}
    noise_sigmas: 0.0
gsm_pi:
  kind: gsm_pi
  grip: command                    # the servo's grip estimate jumps while the fingers move

"""Closed-loop grip regulation: controller core.

Pure controllers (plain-float ``step`` methods, state in attributes, ``reset``,
fault flag) and a Drake ``LeafSystem`` wrapper:

========================================  ===========================================
:class:`GsmPIController`                  PI on the safety margin R_y ([Bogaard] III-H)
:class:`SlipAvoidanceController`          slipping avoidance ([Costanzo] Eqs. 12-14)
:class:`ControlledSlidingController`      first-order descent to f_t / mu ([Costanzo] Eq. 15)
:class:`DeadZonePIDController`            PID with a dead zone on grip force ([USDConvNet] 3.3)
:class:`GripperLagCompensator`            inversion of the gripper's force lag (actuator)
:class:`LuGreObserver`                    rotational LuGre velocity observer ([Costanzo] Eqs. 6-11)
:class:`LuGreUKFObserver`                 filterpy UKF variant of the observer
:class:`ScalarLuGreUKFObserver`           the same UKF in plain floats (~20x faster)
:class:`GripControllerSystem`             Drake wrapper (imported lazily: needs pydrake)
========================================  ===========================================
"""

from __future__ import annotations

from affordance.control.actuator import GripperLagCompensator, GripperLagConfig, pad_force_lag_s
from affordance.control.adapters import (
    max_friction_torque_from_vls,
    min_grip_force_from_vls,
    r_y_from_limit_surface,
)
from affordance.control.base import GripController, wrench_loads
from affordance.control.filters import FirstOrderLowPass, LeadLag, lead_lag_tustin
from affordance.control.gsm_pi import SEED000_N_PER_RAW, GsmPIConfig, GsmPIController
from affordance.control.lugre import LuGreObserver, LuGreParams, LuGrePlant, lugre_step
from affordance.control.pid import DeadZonePIDConfig, DeadZonePIDController
from affordance.control.sliding import (
    ControlledSlidingConfig,
    ControlledSlidingController,
    sliding_alpha,
)
from affordance.control.slip import SlipAvoidanceConfig, SlipAvoidanceController

__all__ = [
    "SEED000_N_PER_RAW",
    "ControlledSlidingConfig",
    "ControlledSlidingController",
    "DeadZonePIDConfig",
    "DeadZonePIDController",
    "FirstOrderLowPass",
    "GripController",
    "GripControllerSystem",
    "GripperLagCompensator",
    "GripperLagConfig",
    "GsmPIConfig",
    "GsmPIController",
    "LeadLag",
    "LuGreObserver",
    "LuGreParams",
    "LuGrePlant",
    "LuGreUKFObserver",
    "ScalarLuGreUKFObserver",
    "SlipAvoidanceConfig",
    "SlipAvoidanceController",
    "lead_lag_tustin",
    "lugre_step",
    "max_friction_torque_from_vls",
    "min_grip_force_from_vls",
    "pad_force_lag_s",
    "r_y_from_limit_surface",
    "sliding_alpha",
    "wrench_loads",
]


def __getattr__(name: str):
    if name == "GripControllerSystem":
        from affordance.control.drake_systems import GripControllerSystem

        return GripControllerSystem
    if name in ("LuGreUKFObserver", "ScalarLuGreUKFObserver"):
        from affordance.control import ukf

        return getattr(ukf, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

"""The typed answer of an affordance query (one entry per queried grasp and load)."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = ["QueryReport"]


@dataclass(frozen=True)
class QueryReport:
    """What a grasp affords under a load, vectorized: every field has shape ``(n,)``.

    Attributes
    ----------
    safe : bool
        The load lies inside the limit surface built from the GPs' lower bounds
        (mean - k sigma, [Vina] Eq. 10 and Fig. 10) *and* the query is not extrapolating.
    slip_probability : float
        P(load outside the limit surface) under the GP posterior (new-observation
        predictive), computed by quadrature (see :mod:`affordance.query.probability`).
    R_y, R_x : float
        Generalized safety margins of [Bogaard] Eq. 5 on the lower-bound surface: torque
        margin at the present force, force margin at the present torque (1 at no load,
        0 on the boundary, negative outside).
    load_ratio : float
        The load as a fraction of the lower-bound boundary along its ray (1 on it).
    slip_mode : str
        ``"rotate"`` or ``"translate"``: the motion the object starts if the load grows
        along its present direction ([Vina] Sec. IV).
    max_translation_force_N : float
        Tangential force the grasp can take at the present torque before slip (the
        translation affordance in the y_H-z_H plane).
    max_rotation_torque_Nm : float
        Torque about x_H the grasp can take at the present tangential force (the rotation
        affordance).
    min_grip_force_N : float
        Smallest grip force whose lower-bound surface holds the load with the requested
        margin (inf if none within the search range).
    extrapolating : bool
        The query is outside what the model was trained on -- a pose outside the training
        data's range, a GP's uncertainty above the threshold, a grip force outside the
        trusted grip range, or a lower bound of 0 -- and is never reported safe
        (:mod:`affordance.query.trust`).
    extrapolation_reason : str
        Why it is extrapolating (``""`` when it is not).
    tangential_force_N, torsion_Nm : float
        The load the query was evaluated at: f_t = |(f_y, f_z)| and tau_n = |t_x| in H.
    f_slip_mean_N, f_slip_std_N, tau_slip_mean_Nm, tau_slip_std_Nm : float
        GP predictive mean and std (new observation) at the query's grasp pose and grip force.
    f_slip_lower_N, tau_slip_lower_Nm : float
        The lower bounds (mean - k sigma, clipped at 0) that span the safe surface.
    grip_force_N : float
        The grip force the query was evaluated at.
    model_adequate : bool
        Whether the model can vouch for its bounds (the misfit flag of the fit:
        :attr:`AffordanceModel.adequacy_notes`); a model that cannot never answers safe.
    """

    safe: np.ndarray
    slip_probability: np.ndarray
    R_y: np.ndarray
    R_x: np.ndarray
    load_ratio: np.ndarray
    slip_mode: np.ndarray
    max_translation_force_N: np.ndarray
    max_rotation_torque_Nm: np.ndarray
    min_grip_force_N: np.ndarray
    extrapolating: np.ndarray
    extrapolation_reason: np.ndarray
    tangential_force_N: np.ndarray
    torsion_Nm: np.ndarray
    f_slip_mean_N: np.ndarray
    f_slip_std_N: np.ndarray
    tau_slip_mean_Nm: np.ndarray
    tau_slip_std_Nm: np.ndarray
    f_slip_lower_N: np.ndarray
    tau_slip_lower_Nm: np.ndarray
    grip_force_N: np.ndarray
    model_adequate: np.ndarray

    def __len__(self) -> int:
        return int(np.asarray(self.safe).shape[0])

    def to_dict(self, index: int | None = None) -> dict:
        """Plain Python values: lists per field, or scalars for one ``index``."""
        out = {}
        for f in fields(self):
            value = np.asarray(getattr(self, f.name))
            value = value[index] if index is not None else value
            if isinstance(value, np.ndarray | np.generic):  # not a str of an object array
                value = value.item() if value.ndim == 0 else value.tolist()
            out[f.name] = value
        return out

    def records(self) -> list[dict]:
        """One JSON-ready dict per query (non-finite floats become ``None``)."""
        rows = []
        for i in range(len(self)):
            row = self.to_dict(i)
            rows.append(
                {
                    k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                    for k, v in row.items()
                }
            )
        return rows

    def to_pandas(self):
        """A :class:`pandas.DataFrame`, one row per query."""
        import pandas as pd

        return pd.DataFrame({f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})

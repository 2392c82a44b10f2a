"""Fit the slip-bound GPs of a campaign dataset and build the affordance model.

[Vina] Sec. III-B / V-B: one GP learns ``f_slip`` from the *sliding* episodes, one learns
``tau_slip`` from the *pushing* episodes (the paper's choice, default here), both against the
grasp pose ``^O x_H`` (``pose_x_m``, Eq. 7).  A second ``tau_slip`` GP is learned from the
*rotating* episodes for the procedure-consistency check of Fig. 12.  The two main GPs and a
limit-surface shape make an :class:`~affordance.query.AffordanceModel`.

Only completed episodes and only the learning columns are used; ``gt_*`` columns are never
touched here (they are validation-only, see :mod:`affordance.pipeline.report`).  The
``fitted`` surface's exponent is fitted to the test pushes, normalized by the GP means: the
only combined-load events of a campaign (say so when you then evaluate on them).
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import numpy as np
import pandas as pd

from affordance.dataset import load
from affordance.gp import KERNELS, SlipBoundGP
from affordance.pipeline.acquisition import COUPLING
from affordance.pipeline.gpfit import ProcedureFit, fit_procedure
from affordance.query import AffordanceModel, fit_superellipse_exponent
from affordance.query.shapes import SHAPES

__all__ = [
    "FitConfig",
    "FitError",
    "FitResult",
    "fit_dataset",
    "fit_events",
    "fit_procedure_gps",
    "select_mean",
    "training_poses",
    "training_sets",
]

BACKENDS = ("gpytorch", "sklearn")
NOISES = ("measured", "free")
TAU_PROCEDURES = ("pushing", "rotating")
MEANS = ("auto", "zero", "constant")
POSES = ("onset", "nominal")
#: The slip-value column of each training procedure.
VALUE_COLUMNS = {"sliding": "f_slip_N", "pushing": "tau_slip_Nm", "rotating": "tau_slip_Nm"}


class FitError(ValueError):
    """A dataset the GPs cannot be fitted on (the message says what is missing)."""


@dc.dataclass(frozen=True)
class FitConfig:
    """How to fit: surface shape, GP backend and settings, which procedure trains tau_slip.

    Attributes (defaults in brackets; measured effects: ``docs/experiments/refit_study.md``,
    ``python benchmarks/study_refit.py``)
    ----------
    surface : ``"linear"``, ``"elliptic"``, ``"virtual"`` or ``"fitted"`` [linear]
        The limit surface between f_slip and tau_slip (:class:`~affordance.query.
        AffordanceModel`; linear: [Vina] Eq. 10).
    backend : ``"gpytorch"`` or ``"sklearn"`` [gpytorch]
        The GP backend (the second one is the reference implementation).
    tau_procedure : ``"auto"``, ``"pushing"`` or ``"rotating"`` [auto]
        Which procedure trains tau_slip; auto: pushing ([Vina]'s choice) when the dataset
        has completed pushing episodes, else rotating.
    mean : ``"zero"``, ``"constant"`` or ``"auto"`` [zero]
        The GP prior mean ([Vina]'s zero); auto keeps the ML-II constant when it raises the
        log marginal likelihood by more than ``0.5 ln n`` nats (BIC's price of one
        parameter).  Why zero: a constant mean's band is the narrower where the length
        scale is too smooth for a feature's shoulders.
    n_restarts, random_state : int [3, 0]
        ML-II's random restarts and their seed.
    k_sigma : float [2.0]
        The band's half width in standard deviations (the lower bound is mean - k sd).
    torsion_exponent : float [1.25]
        k of ``tau_slip ~ f_n^k`` (5/4 for hydroelastic sphere pads); also moves slip values
        measured at another grip force to the reference (the median): f by ``g0 / g``, tau by
        ``(g0 / g)^k`` ([Vina] Eqs. 2-3).
    max_std_ratio : float [0.5]
        A query whose latent std exceeds this share of a GP's prior std ``sigma_f`` is
        extrapolating (:class:`~affordance.query.AffordanceModel`).
    pressure : ``"uniform"`` or ``"hertz"`` [hertz]
        The pads' pressure distribution of the virtual surface ([Costanzo] Sec. II-A).
    min_noise_fraction : float [1e-3]
        ``sigma_n``'s lower bound as a share of the mean target with ``noise="free"`` (the
        F/T extraction's resolution): on a smooth truth ML-II's likelihood is flat below the
        data's own scatter and the band would collapse with ``sigma_n``; 0: the estimator's
        own box.
    pose : ``"onset"`` or ``"nominal"`` [onset]
        The GP input: the grasp pose at slip onset from the joint encoders
        (``pose_onset_x_m``; the pads creep 0.3-0.7 mm before slip; older datasets fall back
        to the nominal with a warning) or the commanded ``pose_x_m`` ([Vina]'s ``^O x_H``).
    noise : ``"measured"`` or ``"free"`` [measured]
        measured: ``sigma_n`` kept inside the extraction noise's 99 % interval
        (:mod:`affordance.pipeline.noise`), so an unresolved edge is not called noise;
        free: [Vina]'s ML-II.
    kernels, kernel_criterion, warps : [("matern32", "matern12"), "cv2", (0, 0.1, 0.3)]
        The candidate kernels, how one is chosen and the arc-length warp strengths
        (:mod:`affordance.pipeline.gpfit`).
    systematic : bool [True]
        Add the calibrated systematic floor (:meth:`~affordance.pipeline.noise.ErrorBudget.
        systematic_at`) to every band: no F/T sensor vouches for 0.1 %.
    correct_bias : bool [True]
        Divide each procedure's calibrated mean bias out of its readings (a lab corrects a
        known bias instead of widening its band by it).
    sensor_gain_rel : float [0.0]
        The F/T sensor's gain accuracy (a real sensor's datasheet value; 0 for the
        simulated one).
    misfit_alpha : float [0.01]
        The misfit flag's significance level.
    min_feature_m : float or None [None]
        The narrowest friction feature the model vouches not to have missed: neighbouring
        poses more than ``min_feature_m + 2 a`` apart (``a``: the pads' contact radius) are
        flagged (:func:`affordance.pipeline.gpfit.max_pose_gap_m`) and an adaptive campaign
        closes such gaps first; None: no check (its cost: docs/LEARNING.md, section 3).
    """

    surface: str = "linear"
    backend: str = "gpytorch"
    tau_procedure: str = "auto"
    mean: str = "zero"
    n_restarts: int = 3
    random_state: int = 0
    k_sigma: float = 2.0
    torsion_exponent: float = 1.25
    max_std_ratio: float = 0.5
    pressure: str = "hertz"
    min_noise_fraction: float = 1e-3
    pose: str = "onset"
    noise: str = "measured"
    kernels: tuple[str, ...] = ("matern32", "matern12")
    kernel_criterion: str = "cv2"
    warps: tuple[float, ...] = (0.0, 0.1, 0.3)
    systematic: bool = True
    correct_bias: bool = True
    sensor_gain_rel: float = 0.0
    misfit_alpha: float = 0.01
    min_feature_m: float | None = None

    @classmethod
    def paper(cls, **kw) -> FitConfig:
        """[Vina]'s fit: the squared exponential, ML-II's own noise level (with the
        ``min_noise_fraction`` floor), no systematic floor; the adequacy is still checked."""
        return cls(**{"noise": "free", "kernels": ("se",), "systematic": False, "warps": (0.0,),
                      "correct_bias": False,
                      "kernel_criterion": "loo", **kw})  # fmt: skip

    def __post_init__(self) -> None:
        if self.noise not in NOISES:
            raise FitError(f"noise must be one of {NOISES}, got {self.noise!r}")
        bad = [k for k in self.kernels if k not in KERNELS]
        if not self.kernels or bad or isinstance(self.kernels, str):
            raise FitError(f"kernels must be a non-empty tuple of {KERNELS}, got {self.kernels!r}")
        if self.kernel_criterion not in ("loo", "cv2", "bic"):
            raise FitError(
                f"kernel_criterion must be 'loo', 'cv2' or 'bic', got {self.kernel_criterion!r}"
            )
        if not (math.isfinite(self.sensor_gain_rel) and 0.0 <= self.sensor_gain_rel < 1.0):
            raise FitError(f"sensor_gain_rel must be in [0, 1), got {self.sensor_gain_rel!r}")
        if not self.warps or any(not (math.isfinite(k) and 0.0 <= k <= 10.0) for k in self.warps):
            raise FitError(f"warps must be kappas in [0, 10] m, got {self.warps!r}")
        if not 0.0 < self.misfit_alpha < 0.5:
            raise FitError(f"misfit_alpha must be in (0, 0.5), got {self.misfit_alpha!r}")
        if self.min_feature_m is not None and not (
            isinstance(self.min_feature_m, (int, float)) and 0.0 <= self.min_feature_m <= 1.0
        ):
            raise FitError(f"min_feature_m must be in [0, 1] m or None, got {self.min_feature_m!r}")
        if self.pose not in POSES:
            raise FitError(f"pose must be one of {POSES}, got {self.pose!r}")
        if not (math.isfinite(self.min_noise_fraction) and 0.0 <= self.min_noise_fraction < 1.0):
            raise FitError(f"min_noise_fraction must be in [0, 1), got {self.min_noise_fraction!r}")
        if self.surface not in SHAPES:
            raise FitError(f"surface must be one of {SHAPES}, got {self.surface!r}")
        if self.backend not in BACKENDS:
            raise FitError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        if self.tau_procedure not in (*TAU_PROCEDURES, "auto"):
            raise FitError(
                f"tau_procedure must be one of {(*TAU_PROCEDURES, 'auto')}, got "
                f"{self.tau_procedure!r}"
            )
        if self.mean not in MEANS:
            raise FitError(f"mean must be one of {MEANS}, got {self.mean!r}")

    def to_dict(self) -> dict:
        d = dc.asdict(self)
        d["kernels"], d["warps"] = list(self.kernels), list(self.warps)
        return d


@dc.dataclass(frozen=True)
class FitResult:
    """The fitted GPs, the affordance model and what they were trained on."""

    model: AffordanceModel
    tau_procedure: str
    f_slip_gp: SlipBoundGP
    tau_slip_gp: SlipBoundGP
    tau_slip_gp_rotating: SlipBoundGP | None
    tau_slip_gp_pushing: SlipBoundGP | None
    training_grip_force_N: float
    n_training: dict[str, int]
    config: FitConfig
    fitted_exponent: float | None
    fit_warnings: tuple[str, ...]
    mean_selection: dict = dc.field(default_factory=dict)
    fits: dict = dc.field(default_factory=dict)

    @property
    def model_adequate(self) -> bool:
        """Whether both of the model's GPs can vouch for their bands (the misfit flag)."""
        return all(self.fits[p].adequacy.adequate for p in ("sliding", self.tau_procedure)
                   if p in self.fits)  # fmt: skip

    def adequacy(self) -> dict:
        """``procedure -> noise, kernel choice and adequacy`` of every fitted GP."""
        return {p: f.to_dict() for p, f in self.fits.items()}

    def push_loads(self, events: pd.DataFrame):
        """:func:`push_loads` at this fit's reference grip force."""
        return push_loads(
            events,
            reference_grip_N=self.training_grip_force_N,
            torsion_exponent=self.config.torsion_exponent,
        )

    def tau_gp(self, procedure: str) -> SlipBoundGP | None:
        """The tau_slip GP trained on ``procedure`` ("pushing" or "rotating"), or None."""
        return {"pushing": self.tau_slip_gp_pushing, "rotating": self.tau_slip_gp_rotating}[
            procedure
        ]

    def hyperparameters(self) -> dict:
        """Fitted hyperparameters of every GP (paper parameterization), JSON-ready."""
        out = {}
        for name, gp in (
            ("f_slip", self.f_slip_gp),
            ("tau_slip_pushing", self.tau_slip_gp_pushing),
            ("tau_slip_rotating", self.tau_slip_gp_rotating),
        ):
            if gp is None:
                continue
            out[name] = {
                "mean": gp.mean if isinstance(gp.mean, str) else "callable",
                "sigma_f": float(gp.sigma_f_),
                "length_scale_m": [float(v) for v in np.atleast_1d(gp.length_scale_)],
                "sigma_n": float(gp.sigma_n_),
                "mean_constant": float(getattr(gp, "mean_constant_", 0.0)),
                "log_marginal_likelihood": float(gp.log_marginal_likelihood_),
                "n_train": int(gp.X_train_.shape[0]),
                "kernel": gp.kernel,
                "warped": gp.input_warp is not None,
                "systematic_rel": float(gp.systematic_rel),
            }
            if name in self.mean_selection:
                out[name]["mean_selection"] = self.mean_selection[name]
        return out

    def to_pandas(self) -> pd.DataFrame:
        """One row per GP with its hyperparameters."""
        rows = [{"gp": k, **v} for k, v in self.hyperparameters().items()]
        return pd.DataFrame(rows)


def _grip_scale(rows: pd.DataFrame, reference_grip_N, exponent: float) -> np.ndarray:
    if reference_grip_N is None:
        return np.ones(len(rows))
    g = rows["grip_force_N"].to_numpy(dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (float(reference_grip_N) / g) ** exponent


def training_poses(rows: pd.DataFrame, pose: str = "onset") -> tuple[np.ndarray, int]:
    """The GP input ``x`` of each row and how many rows fell back to ``pose_x_m``.

    ``pose="onset"``: ``pose_onset_x_m`` where it is recorded and finite, else the
    commanded ``pose_x_m``; ``"nominal"``: ``pose_x_m`` (see :class:`FitConfig`).
    """
    if pose not in POSES:
        raise FitError(f"pose must be one of {POSES}, got {pose!r}")
    x = rows["pose_x_m"].to_numpy(dtype=float)
    if pose == "nominal":
        return x, 0
    onset = (
        rows["pose_onset_x_m"].to_numpy(dtype=float)
        if "pose_onset_x_m" in rows
        else np.full(x.shape, np.nan)
    )
    have = np.isfinite(onset)
    return np.where(have, onset, x), int(np.sum(~have & np.isfinite(x)))


def training_sets(
    events: pd.DataFrame,
    *,
    reference_grip_N: float | None = None,
    torsion_exponent: float = 1.25,
    pose: str = "onset",
    fallbacks: dict | None = None,
    rows_out: dict | None = None,
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``procedure -> (X (n, 1) grasp pose, y (n,))`` of completed and censored training
    episodes (a censored one's ``y`` is its bound: the slip value is above it).

    ``pose``: which grasp pose is the input (:func:`training_poses`); ``fallbacks``, if
    given, receives ``procedure -> number of rows without an onset pose``, ``rows_out`` the
    rows behind each set.  With
    ``reference_grip_N`` the slip values are moved to that grip force (f_slip by
    ``g0 / g``, tau_slip by ``(g0 / g)^k``).  Rows whose value is not finite are dropped.
    """
    _check_columns(events)
    ok = events["status"].isin(("completed", "censored"))  # a censored value is a bound
    out = {}
    for proc, col in VALUE_COLUMNS.items():
        rows = events[ok & (events["procedure"] == proc)]
        k = 1.0 if proc == "sliding" else torsion_exponent
        y = rows[col].to_numpy(dtype=float) * _grip_scale(rows, reference_grip_N, k)
        x, n_fallback = training_poses(rows, pose)
        keep = np.isfinite(y) & np.isfinite(x)
        out[proc] = (x[keep].reshape(-1, 1), y[keep])
        if rows_out is not None:
            rows_out[proc] = rows[keep]
        if fallbacks is not None:
            fallbacks[proc] = n_fallback
    return out


def _check_columns(events: pd.DataFrame) -> None:
    need = ("procedure", "status", "pose_x_m", "grip_force_N", "f_slip_N", "tau_slip_Nm")
    missing = [c for c in need if c not in events.columns]
    if missing:
        raise FitError(f"event table lacks column(s) {missing} (not a slip-event table?)")


def _grip_force(events: pd.DataFrame, caught: list[str]) -> float:
    """The reference grip force: the median over completed training episodes."""
    ok = (events["status"] == "completed") & events["procedure"].isin(list(VALUE_COLUMNS))
    g = events.loc[ok, "grip_force_N"].to_numpy(dtype=float)
    if g.size == 0:
        raise FitError("no completed training episodes (sliding, pushing or rotating)")
    if np.any(~np.isfinite(g) | (g <= 0)):
        raise FitError(f"grip_force_N must be positive and finite, got {g[~(g > 0)][:3]}")
    g0 = float(np.median(g))
    lo, hi = float(np.min(g)), float(np.max(g))
    if hi - lo > 1e-9 * hi:
        caught.append(
            f"training episodes at grip forces {lo:g} .. {hi:g} N: slip values moved to the "
            f"median {g0:g} N with the friction laws ([Vina] Eqs. 2-3)"
        )
    return g0


def select_mean(lml_zero: float, lml_constant: float, n: int) -> str:
    """``"constant"`` when it beats the zero mean by more than ``0.5 ln n`` nats, else ``"zero"``.

    >>> select_mean(-42.6, -38.7, 14), select_mean(24.8, 25.5, 10)
    ('constant', 'zero')
    """
    return "constant" if lml_constant - lml_zero > 0.5 * np.log(max(int(n), 1)) else "zero"


def censored_codes(rows: pd.DataFrame) -> np.ndarray:
    """Per row: 0 an exact slip value, +1 a censored one (the value is above the bound).

    >>> censored_codes(pd.DataFrame({"status": ["completed", "censored"]})).tolist()
    [0, 1]
    """
    return (rows["status"].to_numpy() == "censored").astype(int)


def _fit_gp(proc: str, sets: dict, rows: dict, config: FitConfig, caught: list[str], name: str,
            g0: float, adequacy_check: bool = True):  # fmt: skip
    """The GP of one procedure (:func:`~affordance.pipeline.gpfit.fit_procedure`, the
    procedures it shares the friction map with warping it too); with ``mean="auto"`` both
    means and the record of the choice."""
    X, y = sets[proc]
    codes = censored_codes(rows[proc])
    shared = [(sets[q][0][:, 0], sets[q][1]) for q in COUPLING.get(proc, ()) if sets[q][1].size]
    kw = {"grip_N": g0, "shared": shared, "adequacy_check": adequacy_check,
          "censored": codes if codes.any() else None}  # fmt: skip
    if config.mean != "auto":
        fitted = fit_procedure(proc, X, y, rows[proc], config, **kw)
        selection = None
    else:
        fits = {m: fit_procedure(proc, X, y, rows[proc], dc.replace(config, mean=m), **kw)
                for m in ("zero", "constant")}  # fmt: skip
        lml = {m: float(f.gp.log_marginal_likelihood_) for m, f in fits.items()}
        chosen = select_mean(lml["zero"], lml["constant"], y.size)
        fitted = fits[chosen]
        selection = {
            "chosen": chosen,
            "log_marginal_likelihood": lml,
            "threshold_nats": 0.5 * float(np.log(max(y.size, 1))),
        }
    caught += [f"{name}: {w}" for w in fitted.warnings]
    return fitted, selection


def fit_procedure_gps(
    events: pd.DataFrame, config: FitConfig | None = None, *, adequacy_check: bool = True
) -> dict:
    """``procedure -> fitted GP`` for each training procedure with >= 2 completed episodes,
    fitted as :func:`fit_events` fits them (the adaptive campaign's rounds use it, without
    the adequacy check's extra fit)."""
    config = FitConfig() if config is None else config
    _check_columns(events)
    g0 = _grip_force(events, [])
    rows: dict = {}
    sets = training_sets(events, reference_grip_N=g0, torsion_exponent=config.torsion_exponent,
                         pose=config.pose, rows_out=rows)  # fmt: skip
    out = {}
    for proc, (_, y) in sets.items():
        if y.size >= 2:
            out[proc] = _fit_gp(proc, sets, rows, config, [], proc, g0, adequacy_check)[0].gp
    return out


def _tau_procedure(sets: dict, config: FitConfig) -> str:
    """Which procedure trains the model's tau_slip GP; :class:`FitError` if none can."""
    if sets["sliding"][1].size == 0:
        raise FitError(
            "no completed sliding episodes: f_slip cannot be learned (the dataset needs "
            "procedure 'sliding' episodes with status 'completed')"
        )
    tau_proc = config.tau_procedure
    if tau_proc == "auto":
        tau_proc = "pushing" if sets["pushing"][1].size else "rotating"
        if not sets["rotating"][1].size and tau_proc == "rotating":
            raise FitError("no completed pushing or rotating episodes: tau_slip cannot be learned")
    if sets[tau_proc][1].size == 0:
        raise FitError(
            f"no completed {tau_proc} episodes: tau_slip cannot be learned (choose "
            f"the other tau procedure or add {tau_proc!r} episodes)"
        )
    return tau_proc


def fit_events(events: pd.DataFrame, config: FitConfig | None = None) -> FitResult:
    """Fit the GPs on an event table (the ``Dataset.to_pandas()`` layout).

    Raises :class:`FitError` when there are no completed sliding episodes or no completed
    episodes of the tau procedure, naming what is missing.
    """
    config = FitConfig() if config is None else config
    if not isinstance(events, pd.DataFrame):
        raise FitError(f"events must be a pandas DataFrame, got {type(events).__name__}")
    _check_columns(events)
    caught: list[str] = []
    g0 = _grip_force(events, caught)
    fallbacks: dict[str, int] = {}
    rows: dict = {}
    sets = training_sets(events, reference_grip_N=g0, torsion_exponent=config.torsion_exponent,
                         pose=config.pose, fallbacks=fallbacks, rows_out=rows)  # fmt: skip
    for proc, n_fallback in fallbacks.items():
        if n_fallback:
            caught.append(
                f"{n_fallback} completed {proc} episode(s) without pose_onset_x_m (a dataset "
                "recorded before the onset pose): trained at the commanded pose_x_m"
            )
    tau_proc = _tau_procedure(sets, config)
    selection: dict[str, dict] = {}
    fits: dict[str, ProcedureFit] = {}
    for proc, name in (("sliding", "f_slip"), *((p, f"tau_slip_{p}") for p in TAU_PROCEDURES)):
        if sets[proc][1].size:
            fits[proc], sel = _fit_gp(proc, sets, rows, config, caught, name, g0)
            if sel is not None:
                selection[name] = sel
    f_gp = fits["sliding"].gp
    tau = {p: (fits[p].gp if p in fits else None) for p in TAU_PROCEDURES}
    tau_gp = tau[tau_proc]
    exponent = None
    model_kw = {
        "training_grip_force_N": g0,
        "torsion_exponent": config.torsion_exponent,
        "k_sigma": config.k_sigma,
        "max_std_ratio": config.max_std_ratio,
        "pressure": config.pressure,
    }
    if config.surface == "fitted":
        exponent = _fit_exponent(events, f_gp, tau_gp, g0, config.torsion_exponent)
        model_kw["fitted_exponent"] = exponent
    notes = [f"{p}: {n}" for p in ("sliding", tau_proc) for n in fits[p].adequacy.notes]
    model = AffordanceModel(f_gp, tau_gp, surface=config.surface, adequacy_notes=tuple(notes),
                            **model_kw)  # fmt: skip
    return FitResult(
        model=model,
        tau_procedure=tau_proc,
        f_slip_gp=f_gp,
        tau_slip_gp=tau_gp,
        tau_slip_gp_rotating=tau["rotating"],
        tau_slip_gp_pushing=tau["pushing"],
        training_grip_force_N=g0,
        n_training={p: int(s[1].size) for p, s in sets.items()},
        config=config,
        fitted_exponent=exponent,
        fit_warnings=tuple(caught),
        mean_selection=selection,
        fits=fits,
    )


def push_loads(
    events: pd.DataFrame, *, reference_grip_N: float | None = None, torsion_exponent: float = 1.25
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(pose_x_m, f_t*, |tau_n*|)`` of the completed test pushes.

    With ``reference_grip_N`` the loads are moved to that grip force like the training
    values (exact for a limit surface whose shape does not change with the grip force).
    """
    rows = events[(events["status"] == "completed") & (events["procedure"] == "test_push")]
    x = rows["pose_x_m"].to_numpy(dtype=float)
    f = rows["f_t_star_N"].to_numpy(dtype=float) * _grip_scale(rows, reference_grip_N, 1.0)
    t = np.abs(rows["tau_n_star_Nm"].to_numpy(dtype=float)) * _grip_scale(
        rows, reference_grip_N, torsion_exponent
    )
    keep = np.isfinite(x) & np.isfinite(f) & np.isfinite(t)
    return x[keep], f[keep], t[keep]


def _fit_exponent(events, f_gp, tau_gp, g0: float, k: float) -> float:
    x, f, t = push_loads(events, reference_grip_N=g0, torsion_exponent=k)
    if x.size < 2:
        raise FitError(
            f"surface 'fitted' needs >= 2 completed test pushes (combined loads), got {x.size}"
        )
    X = x.reshape(-1, 1)
    return fit_superellipse_exponent(f / f_gp.predict(X), t / tau_gp.predict(X))


def fit_dataset(path, config: FitConfig | None = None) -> FitResult:
    """Load the dataset at ``path`` (:func:`affordance.dataset.load`) and fit it."""
    path = Path(path)
    if not path.is_dir():
        raise FitError(f"{path}: no such dataset folder")
    return fit_events(load(path).to_pandas(), config)

"""LuGre rotational model and velocity observer ([Costanzo] Eqs. 6-11) at 650 Hz."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from affordance.control.lugre import LuGreObserver, LuGreParams, LuGrePlant, expm2, lugre_step
from affordance.control.ukf import (
    UKF_MEASUREMENT_STD_NM,
    UKF_OMEGA_WALK_STD,
    LuGreUKFObserver,
    ScalarLuGreUKFObserver,
)

DT = 1.0 / 650.0
S0, S1, J = 40.0, 0.06, 1e-3  # [Costanzo] Sec. IV
G = 0.02  # max static friction torque, N m


def _a_matrix(beta: float, gain: float) -> np.ndarray:
    return np.array([[-beta, 1.0], [-gain * S0, -gain * S1]])


def _load(t: float) -> float:
    """Stick (0.5 g), then steady sliding (1.5 g), then a 1 Hz oscillating slide."""
    if t < 0.5:
        return 0.5 * G
    if t < 1.5:
        return 1.5 * G
    return 2.0 * G + 0.3 * G * math.sin(2.0 * math.pi * t)


@pytest.mark.parametrize(
    "a",
    [
        [[-333.0, 1.0], [-4.004e7, -6.006e4]],  # the observer while sliding (stiff, real)
        [[0.0, 1.0], [-8e4, -120.0]],  # l = 1: complex pair
        [[-1.0, 1.0], [0.0, -1.0]],  # repeated eigenvalue (series branch)
        [[0.3, -2.0], [1.5, 0.1]],  # unstable, complex
        [[0.0, 0.0], [0.0, 0.0]],
    ],
)
def test_expm2_matches_scipy(a: list[list[float]]) -> None:
    a = np.asarray(a)
    mine = np.array(expm2(*a.ravel(), DT)).reshape(2, 2)
    ref = expm(a * DT)
    np.testing.assert_allclose(mine, ref, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(ref).max()))


@pytest.mark.parametrize("l_gain", [0.1, 1.0, 1e3, 1e5])
@pytest.mark.parametrize("beta", [0.0, 1.0, 1e3, 6e4, 1e6])
def test_exponential_step_is_stable_where_euler_is_not(l_gain: float, beta: float) -> None:
    a = _a_matrix(beta, (1.0 + l_gain) / J)
    assert np.trace(a) < 0 and np.linalg.det(a) > 0  # Hurwitz for every beta >= 0
    phi = np.array(expm2(*a.ravel(), DT)).reshape(2, 2)
    assert max(abs(np.linalg.eigvals(phi))) < 1.0
    if l_gain >= 1e3:  # [Costanzo]'s l: explicit Euler's amplification is ~|1 - 6e4 dt| ~ 90
        assert max(abs(np.linalg.eigvals(np.eye(2) + a * DT))) > 1.0


def test_observer_first_step_by_hand() -> None:
    """From rest (beta = 0): x1 = x_eq + expm(A dt) (0 - x_eq), x_eq = (y / sigma0, 0)."""
    y = 0.01
    a = _a_matrix(0.0, (1.0 + 1e3) / J)
    x_eq = np.array([y / S0, 0.0])
    x1 = x_eq + expm(a * DT) @ (-x_eq)
    obs = LuGreObserver(LuGreParams(S0, S1, J), gain_l=1e3)
    obs.step(y, G, DT)
    np.testing.assert_allclose([obs.zeta_hat, obs.omega_hat], x1, rtol=1e-9, atol=1e-15)


def test_plant_matches_a_stiff_reference_integrator() -> None:
    """The exponential sub-stepping plant against scipy's Radau on Eqs. 6-7."""

    def rhs(t, x):
        z, w = x
        return [w - S0 / G * z * abs(w), (-S0 * z - S1 * w + 1.5 * G) / J]

    sol = solve_ivp(rhs, (0.0, 0.3), [0.0, 0.0], method="Radau", rtol=1e-10, atol=1e-13)
    plant = LuGrePlant(LuGreParams(S0, S1, J))
    for _ in range(195):  # 0.3 s at 650 Hz
        plant.step(1.5 * G, G, DT, substeps=100)
    assert plant.omega == pytest.approx(sol.y[1, -1], rel=1e-3)
    assert plant.zeta == pytest.approx(sol.y[0, -1], rel=1e-4)


def _track(observer_step, seconds: float = 2.5, noise_Nm: float = 0.0, rng=None):
    plant = LuGrePlant(LuGreParams(S0, S1, J))
    ts, err, omega = [], [], []
    y = plant.y
    for k in range(int(seconds / DT)):
        t = k * DT
        ym = y + (noise_Nm * rng.standard_normal() if noise_Nm else 0.0)
        w_hat = observer_step(ym)
        ts.append(t)
        err.append(w_hat - plant.omega)
        omega.append(plant.omega)
        y = plant.step(_load(t), G, DT, substeps=20)
    return np.array(ts), np.array(err), np.array(omega)


@pytest.mark.parametrize("l_gain", [0.5, 1.0, 10.0, 1e3, 1e4])
def test_observer_converges_to_the_true_velocity(l_gain: float) -> None:
    """[Costanzo] Eq. 11: omega_hat -> omega for any positive l (here from a wrong start)."""
    obs = LuGreObserver(LuGreParams(S0, S1, J), gain_l=l_gain)
    obs.reset(zeta_hat=-3e-4, omega_hat=2.0)
    ts, err, omega = _track(lambda y: obs.step(y, G, DT))
    stick = (ts > 0.3) & (ts < 0.5)
    slide = (ts > 1.2) & (ts < 1.5)
    wave = ts > 2.0
    assert np.abs(err[stick]).max() < 1e-4  # true omega ~ 0
    assert omega[slide].min() == pytest.approx((1.5 * G - G) / S1, rel=1e-6)  # steady sliding
    assert np.abs(err[slide]).max() < 1e-6 * (1.0 + 1.0 / l_gain)
    assert np.abs(err[wave]).max() < 0.03 * np.abs(omega[wave]).max()


def test_observer_stays_bounded_under_wild_inputs(rng: np.random.Generator) -> None:
    obs = LuGreObserver()
    for y, g in zip(rng.normal(0, 0.5, 20000), rng.uniform(1e-4, 1.0, 20000), strict=True):
        w = obs.step(float(y), float(g), DT)
        assert math.isfinite(w)
    # bounded by the largest equilibrium |omega_eq| <= |y| / sigma1 for any beta
    assert abs(obs.omega_hat) < 3.0 / S1


def test_lugre_step_fixed_point_is_the_continuous_equilibrium() -> None:
    """Steady sliding: zeta = g sign(omega) / sigma0, omega = (u - g) / sigma1."""
    u = 1.5 * G
    z, w = G / S0, (u - G) / S1
    z1, w1 = lugre_step(z, w, u, G, (1 + 1e3) / J, S0, S1, DT)
    assert (z1, w1) == pytest.approx((z, w), rel=1e-12)


def test_ukf_variant_converges_and_is_less_noisy(seed: int) -> None:
    """UKF (random-walk omega) vs the high-gain observer on the same truth and noise."""
    ukf = LuGreUKFObserver(measurement_std_Nm=1e-3)
    ts, err, omega = _track(lambda y: ukf.step(y, G))
    slide = (ts > 1.2) & (ts < 1.5)
    assert np.abs(err[slide]).max() < 1e-3 * omega[slide].max()

    obs = LuGreObserver()
    ukf = LuGreUKFObserver(measurement_std_Nm=1e-3)
    noise = 1e-3
    ts, e_obs, _ = _track(
        lambda y: obs.step(y, G, DT), noise_Nm=noise, rng=np.random.default_rng(seed)
    )
    _, e_ukf, _ = _track(lambda y: ukf.step(y, G), noise_Nm=noise, rng=np.random.default_rng(seed))
    quiet = ((ts > 0.3) & (ts < 0.5)) | ((ts > 1.2) & (ts < 1.5))
    rms_obs = float(np.sqrt(np.mean(e_obs[quiet] ** 2)))
    rms_ukf = float(np.sqrt(np.mean(e_ukf[quiet] ** 2)))
    assert rms_ukf < 0.8 * rms_obs


def _reversing_run(rng: np.random.Generator, seconds: float = 3.0):
    """(y, g) of a LuGre plant: stick, a slide, then slides both ways, with wrist noise
    and a varying g (the grip changes)."""
    plant = LuGrePlant(LuGreParams(S0, S1, J))
    for k in range(int(seconds / DT)):
        t = k * DT
        g = G * (1.0 + 0.3 * math.sin(t))
        u = 0.5 * G if t < 0.5 else (1.5 * G if t < 1.2 else -1.8 * G * math.sin(3.0 * t))
        y = plant.step(u, g, DT, substeps=20) + UKF_MEASUREMENT_STD_NM * rng.standard_normal()
        yield float(y), g


@pytest.mark.parametrize("omega_walk_std", [0.1, UKF_OMEGA_WALK_STD, 7.0])
def test_scalar_ukf_is_filterpys_ukf_step_for_step(omega_walk_std: float, seed: int) -> None:
    """The plain-float UKF against filterpy's, both started each step from filterpy's state,
    along a noisy run with sticks and slides both ways: the same estimate and covariance to
    float rounding (1e-12 of each entry's scale; 1e-11 for the smallest, p_zz)."""
    args = {"measurement_std_Nm": UKF_MEASUREMENT_STD_NM, "omega_walk_std": omega_walk_std}
    ref, fast = LuGreUKFObserver(**args), ScalarLuGreUKFObserver(**args)
    worst = np.zeros(5)
    for y, g in _reversing_run(np.random.default_rng(seed)):
        fast.zeta_hat, fast.omega_hat = ref.zeta_hat, ref.omega_hat
        fast.p_zz, fast.p_zw, fast.p_ww = ref.p_zz, ref.p_zw, ref.p_ww
        assert fast.step(y, g, DT) == pytest.approx(ref.step(y, g, DT), abs=1e-12 * g / S1)
        scale = [g / S0, g / S1, ref.p_zz, math.sqrt(ref.p_zz * ref.p_ww), ref.p_ww]
        diff = [
            fast.zeta_hat - ref.zeta_hat,
            fast.omega_hat - ref.omega_hat,
            fast.p_zz - ref.p_zz,
            fast.p_zw - ref.p_zw,
            fast.p_ww - ref.p_ww,
        ]
        worst = np.maximum(worst, np.abs(diff) / scale)
    assert all(worst < [1e-12, 1e-12, 1e-11, 1e-12, 1e-12]), worst


def test_slip_avoidance_ukf_controller_matches_the_filterpy_reference(seed: int) -> None:
    """The closed-loop UKF controller (scalar observer) and the same controller on filterpy,
    run freely on the same noisy reversing slides: the same commands to float rounding as
    the filter amplifies it (measured <= 1e-10 of the peak command)."""
    from affordance.control.slip import PeakHold, SlipAvoidanceConfig
    from affordance.control.ukf import SlipAvoidanceUKFController

    def make(implementation: str) -> SlipAvoidanceUKFController:
        ctrl = SlipAvoidanceUKFController(
            lambda f_t, tau: abs(tau) / 0.002,
            lambda f, f_t, tau: G,
            SlipAvoidanceConfig(hold=PeakHold(0.05)),
            implementation=implementation,
        )
        ctrl.reset(5.0)
        return ctrl

    fast, ref = make("scalar"), make("filterpy")
    run = list(_reversing_run(np.random.default_rng(seed)))
    u_ref = np.array([ref.step(0.0, y, DT) for y, _ in run])
    u_fast = np.array([fast.step(0.0, y, DT) for y, _ in run])
    assert u_ref.max() > 5.0 * u_ref.min()  # the slides drive the dynamic term
    np.testing.assert_allclose(u_fast, u_ref, rtol=0, atol=1e-9 * u_ref.max())
    with pytest.raises(ValueError, match="implementation"):
        make("numpy")


def test_slip_avoidance_ukf_variant_state_faults_and_dynamic_term() -> None:
    """The UKF controller variant: its flat state (estimate and covariance) reproduces the
    run when restored; NaN holds; a sliding rotation raises the command above the static
    term (the dynamic term); it refuses an input low-pass (its noise model replaces it)."""
    from affordance.control.slip import ObserverFilter, PeakHold, SlipAvoidanceConfig
    from affordance.control.ukf import SlipAvoidanceUKFController

    def make():
        return SlipAvoidanceUKFController(
            lambda f_t, tau: abs(tau) / 0.002,  # 1 N of grip per 2 mN m
            lambda f, f_t, tau: G,
            SlipAvoidanceConfig(hold=PeakHold(0.05)),
        )

    plant, ctrl = LuGrePlant(), make()
    ctrl.reset(5.0)
    ys = [plant.step(_load(k * DT), G, DT, substeps=20) for k in range(int(1.0 / DT))]
    for y in ys[:400]:  # stick, then the slide begins at 0.5 s
        ctrl.step(0.0, y, DT)
    snapshot = ctrl.get_state()
    first = [ctrl.step(0.0, y, DT) for y in ys[400:]]
    again = make()
    again.set_state(snapshot)
    assert [again.step(0.0, y, DT) for y in ys[400:]] == pytest.approx(first, abs=1e-12)
    assert ctrl.omega_hat > 0.5 * plant.omega > 0  # it sees the slide ...
    assert ctrl.command_N > ctrl.static_force_N + 0.5  # ... and grips harder for it
    state = ctrl.get_state()
    assert ctrl.step(0.0, math.nan, DT) == ctrl.command_N and ctrl.fault
    assert ctrl.get_state()[:-1] == state[:-1]
    with pytest.raises(ValueError, match="observer_filter_s"):
        SlipAvoidanceUKFController(
            lambda f_t, tau: 1.0,
            lambda f, f_t, tau: G,
            SlipAvoidanceConfig(observer_filter=ObserverFilter(0.01)),
        )

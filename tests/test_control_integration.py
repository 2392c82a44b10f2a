"""Controllers on the real virtual limit surface (skipped until it exists).

Also the adapters on small fakes, so that their contract is tested either way.
"""

from __future__ import annotations

import math

import pytest

from affordance.control import (
    SlipAvoidanceController,
    max_friction_torque_from_vls,
    min_grip_force_from_vls,
    r_y_from_limit_surface,
)

DT = 1.0 / 650.0


class _FakeVLS:
    """Uniform disk, crude: f~_tLS = c~/sqrt(1 + c~^2), tau~_LS = 1/sqrt(1 + c~^2)."""

    def __init__(self, mu: float, normal_force_N: float, contact_radius_m: float) -> None:
        self.mu, self.f_n, self.r = mu, normal_force_N, contact_radius_m

    def cor_from_wrench(self, force_N, torque_Nm):
        k = (2.0 / 3.0) * self.r  # tau_max / f_max
        return (force_N / self.mu) / max(torque_Nm / k, 1e-12) if torque_Nm > 0 else 1e3

    def wrench_at_cor(self, c_m):
        c = c_m / self.r
        s = math.sqrt(1.0 + c * c)
        return self.mu * self.f_n * c / s, (2.0 / 3.0) * self.r * self.mu * self.f_n / s

    def min_grip_force_N(self, force_N, torque_Nm):
        return math.hypot(force_N / self.mu, torque_Nm / ((2.0 / 3.0) * self.r * self.mu))


def test_adapters_on_a_fake_surface() -> None:
    g = max_friction_torque_from_vls(lambda f: _FakeVLS(0.8, f, 0.01), 0.01)
    f_ls = min_grip_force_from_vls(_FakeVLS(0.8, 1.0, 0.01))
    assert f_ls(-2.0, 0.0) == pytest.approx(2.5)  # Coulomb: f_t / mu, sign-free
    # g grows linearly with the grip (both LS components scale with f_n)
    assert g(10.0, 1.0, 0.01) == pytest.approx(2.0 * g(5.0, 1.0, 0.01), rel=1e-12)
    # pure torsion: the CoR is the centre, g = tau_max = (2/3) r mu f_n
    assert g(5.0, 0.0, 0.01) == pytest.approx((2.0 / 3.0) * 0.01 * 0.8 * 5.0, rel=1e-3)

    class _Ellipse:
        def __init__(self, f):
            self.f = f

        def safety_margins(self, force_N, torque_Nm):
            return 1.0 - torque_Nm / (0.004 * self.f), 1.0 - force_N / self.f

    assert r_y_from_limit_surface(_Ellipse)(4.0, 1.0, -0.008) == pytest.approx(0.5)


def test_slip_avoidance_on_the_real_virtual_limit_surface() -> None:
    ls = pytest.importorskip("affordance.limit_surface")
    vls_cls = getattr(ls, "VirtualLimitSurface", None)
    if vls_cls is None:
        pytest.skip("affordance.limit_surface.VirtualLimitSurface is not there yet")
    mu, radius = 0.8, 0.01

    def vls_at(f_n: float):
        return vls_cls(mu, f_n, radius, pressure="uniform")

    f_ls = min_grip_force_from_vls(vls_at(1.0))
    g = max_friction_torque_from_vls(vls_at, radius)
    assert f_ls(2.0, 0.0) == pytest.approx(2.0 / mu, rel=0.02)  # [Costanzo] Eq. 13, pure force
    assert f_ls(2.0, 0.01) > f_ls(2.0, 0.0)
    assert g(10.0, 1.0, 0.01) > g(5.0, 1.0, 0.01) > 0.0
    ctrl = SlipAvoidanceController(f_ls, g)
    for _ in range(650):
        u = ctrl.step(2.0, 0.0, DT)
    assert u == pytest.approx(1.1 * f_ls(2.0, 0.0), rel=1e-9)
    assert math.isfinite(ctrl.step(2.0, 0.01, DT)) and not ctrl.fault

"""Tests for affordance.grasp: grasp matrix, internal wrench, hand loads, wrench transforms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from affordance import grasp as gr

# --------------------------------------------------------------------------- helpers


def _random_pose(rng) -> tuple[np.ndarray, np.ndarray]:
    R = Rotation.random(random_state=rng).as_matrix()
    return R, rng.uniform(-0.5, 0.5, size=3)


def _homogeneous(R, p) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, p
    return X


def _inverse(R, p) -> tuple[np.ndarray, np.ndarray]:
    return R.T, -R.T @ p


def _transform_twist(twist_A, R, p):
    """Second implementation: twist [v_Ao, w] in A -> [v_Bo, w] in B (X_BA = (R, p))."""
    w_B = R @ twist_A[3:]
    v_B = R @ twist_A[:3] - np.cross(w_B, p)  # v_Bo = v_Ao + w x (p_Bo - p_Ao)
    return np.concatenate([v_B, w_B])


# --------------------------------------------------------------------------- [Costanzo] Eqs. 1-2


def test_grasp_matrix_and_internal_map_structure(rng):
    W, Vp = gr.grasp_matrix(), gr.internal_wrench_map()
    assert W.shape == Vp.shape == (6, 12)
    h1, h2 = rng.normal(size=(2, 40, 6))
    stacked = np.concatenate([h1, h2], axis=-1)
    np.testing.assert_allclose(stacked @ W.T, h1 + h2)
    np.testing.assert_allclose(stacked @ Vp.T, 0.5 * (h1 - h2))
    np.testing.assert_allclose(gr.external_wrench(h1, h2), stacked @ W.T)
    np.testing.assert_allclose(gr.internal_wrench(h1, h2), stacked @ Vp.T)
    # V spans the null space of W, and [W; V^+] is invertible: h1 = hE/2 + hI, h2 = hE/2 - hI
    np.testing.assert_allclose(W @ Vp.T, 0.0)
    assert np.linalg.matrix_rank(np.vstack([W, Vp])) == 12
    h_e, h_i = gr.external_wrench(h1, h2), gr.internal_wrench(h1, h2)
    np.testing.assert_allclose(0.5 * h_e + h_i, h1)
    np.testing.assert_allclose(0.5 * h_e - h_i, h2)


@pytest.mark.parametrize("normal_axis", ["x", "y", "z", 0, 2])
@pytest.mark.parametrize("pad_force_N", [0.0, 3.5, 40.0])
def test_equal_and_opposite_pads(normal_axis, pad_force_N):
    axis = {"x": 0, "y": 1, "z": 2}.get(normal_axis, normal_axis)
    h1 = np.zeros(6)
    h1[axis] = pad_force_N
    h2 = -h1
    np.testing.assert_allclose(gr.external_wrench(h1, h2), 0.0)
    f_n, f_t, tau_n = gr.grasp_loads(h1, h2, normal_axis=normal_axis)
    assert f_n == pytest.approx(pad_force_N)
    assert f_t == 0.0
    assert tau_n == 0.0


def test_grasp_loads_picks_the_right_axis():
    # [Costanzo] frame: z_g normal, y_g along the tangential force, torsion about z_g
    h1 = np.array([0.0, 1.5, 10.0, 0.3, -0.2, 0.05])
    h2 = np.array([0.0, 0.5, -10.0, 0.1, 0.2, 0.15])
    f_n, f_t, tau_n = gr.grasp_loads(h1, h2, normal_axis="z")
    assert (f_n, f_t, tau_n) == (pytest.approx(10.0), pytest.approx(2.0), pytest.approx(0.2))
    # the same pads read in the hand frame (x_H normal) by a cyclic relabelling z->x, x->y, y->z
    perm = [2, 0, 1, 5, 3, 4]
    loads_x = gr.grasp_loads(h1[perm], h2[perm], normal_axis="x")
    np.testing.assert_allclose(loads_x, (f_n, f_t, tau_n))
    # default is the hand frame of [Vina] (x)
    np.testing.assert_allclose(gr.grasp_loads(h1[perm], h2[perm]), loads_x)


def test_grasp_loads_vectorized_matches_loop(rng):
    h1, h2 = rng.normal(size=(2, 25, 6))
    loads = gr.grasp_loads(h1, h2)
    assert loads.grasping_force_N.shape == (25,)
    for i in range(25):
        one = gr.grasp_loads(h1[i], h2[i])
        np.testing.assert_allclose([x[i] for x in loads], one)


# --------------------------------------------------------------------------- hand frame


@pytest.mark.parametrize("torque_Nm", [-0.7, 0.0, 0.25])
def test_pure_torque_about_x_is_pure_torsion(torque_Nm):
    loads = gr.hand_loads([0, 0, 0, torque_Nm, 0, 0])
    assert loads.tangential_force_N == 0.0
    assert loads.normal_force_N == 0.0
    assert loads.torsion_Nm == pytest.approx(abs(torque_Nm))
    assert loads.torsion_signed_Nm == pytest.approx(torque_Nm)
    np.testing.assert_array_equal(loads.tangential_direction, [0.0, 0.0])


def test_hand_loads_components(rng):
    w = rng.normal(size=(30, 6))
    loads = gr.hand_loads(w)
    np.testing.assert_allclose(loads.normal_force_N, w[:, 0])
    np.testing.assert_allclose(loads.tangential_force_N, np.linalg.norm(w[:, 1:3], axis=1))
    np.testing.assert_allclose(loads.torsion_signed_Nm, w[:, 3])
    np.testing.assert_allclose(loads.torsion_Nm, np.abs(w[:, 3]))
    # direction is a unit vector that rebuilds the tangential force
    np.testing.assert_allclose(np.linalg.norm(loads.tangential_direction, axis=1), 1.0)
    np.testing.assert_allclose(
        loads.tangential_direction * loads.tangential_force_N[:, None], w[:, 1:3], atol=1e-12
    )
    np.testing.assert_allclose(np.cos(loads.tangential_angle_rad), loads.tangential_direction[:, 0])
    # torques about y_H, z_H and the normal force do not change f_t or tau_n
    w2 = w.copy()
    w2[:, [0, 4, 5]] = rng.normal(size=(30, 3))
    np.testing.assert_allclose(gr.hand_loads(w2).tangential_force_N, loads.tangential_force_N)
    np.testing.assert_allclose(gr.hand_loads(w2).torsion_Nm, loads.torsion_Nm)


def test_hand_loads_to_pandas(rng):
    w = rng.normal(size=(7, 6))
    df = gr.hand_loads(w).to_pandas()
    assert len(df) == 7
    assert list(df.columns) == [
        "normal_force_N",
        "tangential_force_N",
        "torsion_Nm",
        "torsion_signed_Nm",
        "tangential_direction_y",
        "tangential_direction_z",
        "tangential_angle_rad",
    ]
    np.testing.assert_allclose(df["tangential_direction_z"] * df["tangential_force_N"], w[:, 2])
    one = gr.hand_loads(w[0], normal_axis="z").to_pandas()
    assert len(one) == 1
    assert "tangential_direction_x" in one.columns
    assert one["torsion_signed_Nm"].iloc[0] == pytest.approx(w[0, 5])


# --------------------------------------------------------------------------- Drake order


def test_drake_order_round_trip(rng):
    w = rng.normal(size=(4, 3, 6))
    d = gr.wrench_to_drake(w)
    np.testing.assert_array_equal(d[..., :3], w[..., 3:])
    np.testing.assert_array_equal(gr.wrench_from_drake(d), w)


@pytest.mark.drake
def test_drake_spatial_force_and_shift_agree(rng):
    pytest.importorskip("pydrake")
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.math import SpatialForce

    w_A = rng.normal(size=6)
    F_Ao_A = SpatialForce(gr.wrench_to_drake(w_A))
    np.testing.assert_allclose(gr.wrench_from_drake(F_Ao_A), w_A)
    R, p = _random_pose(rng)
    X_BA = RigidTransform(RotationMatrix(R), p)
    F_Bo_B = F_Ao_A.Rotate(X_BA.rotation()).Shift(-p)
    ours = gr.transform_wrench(w_A, X_BA)
    np.testing.assert_allclose(ours, gr.wrench_from_drake(F_Bo_B), atol=1e-12)
    np.testing.assert_allclose(gr.transform_wrench(w_A, (X_BA.rotation(), p)), ours, atol=1e-12)


# --------------------------------------------------------------------------- transforms


def test_transform_wrench_hand_computed_lever_arm():
    # sensor S 0.2 m below the hand origin along -z_H, rotated 90 deg about z_H
    R_HS = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    p_HS = np.array([0.0, 0.0, -0.2])
    w_S = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.1])  # 5 N along x_S, 0.1 N·m about z_S
    w_H = gr.transform_wrench(w_S, (R_HS, p_HS))
    # force: x_S = y_H  ->  (0, 5, 0); torque: (0,0,0.1) + (0,0,-0.2) x (0,5,0) = (1, 0, 0.1)
    np.testing.assert_allclose(w_H, [0.0, 5.0, 0.0, 1.0, 0.0, 0.1], atol=1e-12)


def test_transform_wrench_round_trip_and_input_forms(rng):
    w = rng.normal(size=(20, 6))
    R, p = _random_pose(rng)
    w_B = gr.transform_wrench(w, (R, p))
    np.testing.assert_allclose(gr.transform_wrench(w_B, _inverse(R, p)), w, atol=1e-12)
    np.testing.assert_allclose(gr.transform_wrench(w, _homogeneous(R, p)), w_B, atol=1e-12)
    # batched transforms, one per wrench
    Rs = Rotation.random(20, random_state=rng).as_matrix()
    ps = rng.normal(size=(20, 3))
    batched = gr.transform_wrench(w, (Rs, ps))
    for i in (0, 7, 19):
        np.testing.assert_allclose(batched[i], gr.transform_wrench(w[i], (Rs[i], ps[i])))


def test_transform_wrench_pure_translation_keeps_force(rng):
    w = rng.normal(size=6)
    p = rng.normal(size=3)
    out = gr.transform_wrench(w, (np.eye(3), p))
    np.testing.assert_allclose(out[:3], w[:3])
    np.testing.assert_allclose(out[3:], w[3:] + np.cross(p, w[:3]))


_unit = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
_vec3 = st.tuples(_unit, _unit, _unit).map(np.array)
_quat = st.tuples(_unit, _unit, _unit, _unit).filter(lambda q: np.dot(q, q) > 1e-2)


def _rot(q) -> np.ndarray:
    return Rotation.from_quat(np.asarray(q) / np.linalg.norm(q)).as_matrix()


@settings(max_examples=60, deadline=None, derandomize=True)
@given(q=_quat, p=_vec3, f=_vec3, tau=_vec3, v=_vec3, w=_vec3)
def test_transform_wrench_preserves_power(q, p, f, tau, v, w):
    R = _rot(q)
    wrench_A = np.concatenate([f, tau])
    twist_A = np.concatenate([v, w])
    wrench_B = gr.transform_wrench(wrench_A, (R, p))
    twist_B = _transform_twist(twist_A, R, p)
    assert wrench_B @ twist_B == pytest.approx(wrench_A @ twist_A, abs=1e-12)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(q1=_quat, p1=_vec3, q2=_quat, p2=_vec3, f=_vec3, tau=_vec3)
def test_transform_wrench_composes(q1, p1, q2, p2, f, tau):
    X_BA = _homogeneous(_rot(q1), p1)
    X_CB = _homogeneous(_rot(q2), p2)
    w = np.concatenate([f, tau])
    two_steps = gr.transform_wrench(gr.transform_wrench(w, X_BA), X_CB)
    np.testing.assert_allclose(two_steps, gr.transform_wrench(w, X_CB @ X_BA), atol=1e-12)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: gr.hand_loads([1.0, 2.0, 3.0]), r"wrench_H must have shape \(\.\.\., 6\)"),
        (lambda: gr.hand_loads(np.zeros((3, 5))), "wrench_H must have shape"),
        (lambda: gr.hand_loads(1.0), "wrench_H must have shape"),
        (lambda: gr.hand_loads([0, 0, np.nan, 0, 0, 0]), "wrench_H must be finite"),
        (lambda: gr.hand_loads(np.zeros(6), normal_axis="w"), "normal_axis"),
        (lambda: gr.grasp_loads(np.zeros(6), np.zeros(6), normal_axis=3), "normal_axis"),
        (lambda: gr.external_wrench(np.zeros(5), np.zeros(6)), "h1_g must have shape"),
        (lambda: gr.internal_wrench(np.zeros(6), [0, 0, 0, np.inf, 0, 0]), "h2_g must be finite"),
        (lambda: gr.external_wrench(np.zeros((3, 6)), np.zeros((2, 6))), "broadcastable"),
        (lambda: gr.wrench_from_drake(np.zeros(7)), "v must have shape"),
        (lambda: gr.transform_wrench(np.zeros(4), np.eye(4)), "wrench_A must have shape"),
        (lambda: gr.transform_wrench(np.zeros(6), np.eye(3)), "X_BA must be a"),
        (lambda: gr.transform_wrench(np.zeros(6), 2 * np.eye(4)), "orthonormal"),
        (
            lambda: gr.transform_wrench(np.zeros(6), (np.diag([1, 1, -1]), np.zeros(3))),
            r"determinant \+1",
        ),
        (lambda: gr.transform_wrench(np.zeros(6), (np.eye(3), np.zeros(2))), "translation"),
        (lambda: gr.transform_wrench(np.zeros(6), (np.eye(3), [np.nan, 0, 0])), "finite"),
    ],
)
def test_bad_input_names_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()

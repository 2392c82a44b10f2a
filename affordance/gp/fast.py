"""Numpy-only GP prediction for control loops: cached Cholesky factor and weights.

:class:`FastGPPredictor` holds everything that does not depend on the query:
the training inputs already mapped to kernel units ``u = (A^T x + b - z0) / (s l)``
(input map, normalization and length scales folded into one affine map), the
weights ``w = s_y sigma_f^2 K_y^-1 (y - c)`` and the scaled inverse Cholesky
factor ``B = s_y sigma_f^2 L^-1`` (``K_y = L L^T``, with the jitter the fit
used). A query then costs ``n * (d + 3)`` flops plus one ``n x n`` matrix
vector product:

.. math::

    e_i = \\kappa(|u - u_i|), \\quad
    \\mu = m_0 + w^\\top e + m(x), \\quad
    \\sigma_f^2(x) = v_0 - |B e|^2 \\;(+\\,\\sigma_n^2 \\text{ for observations})

with ``kappa(r) = exp(-r**2 / 2)`` for the squared exponential of [Vina]
(the default, computed as before from the squared distance, no square root)
and the unit-variance Matérn function of :mod:`affordance.gp.matern` otherwise.

It agrees with :meth:`affordance.gp.SlipBoundGP.predict` to about 1e-12
relative on well-conditioned problems (the tests hold it to 1e-10).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_triangular

from affordance._validation import as_finite, as_nonnegative
from affordance.gp.kernel import check_kernel
from affordance.gp.matern import MATERN_NU, matern_of_distance
from affordance.gp.warp import check_warp, warp_inputs

__all__ = ["FastGPPredictor"]

_KINDS = ("latent", "observation")

#: Up to this many training points the batch variance uses the cached ``B = s L^-1``.
_SMALL_N = 64


def _check_kind(kind: str) -> None:
    if kind not in _KINDS:
        raise ValueError(f"kind must be 'latent' or 'observation', got {kind!r}")


class FastGPPredictor:
    """Posterior mean and standard deviation of a fitted ARD GP, numpy only.

    Build it with :meth:`affordance.gp.SlipBoundGP.fit` (attribute
    ``predictor_``) rather than by hand.

    Parameters
    ----------
    U_train : (n, d) training inputs in kernel units.
    L : (n, n) lower Cholesky factor of the normalized ``K_y`` (jitter included).
    alpha : (n,) ``K_y^-1 (y_n - c_n)`` in normalized units.
    signal_var : normalized ``sigma_f**2``.
    input_matrix, input_offset : (d_in, d) and (d,) with ``u = x @ input_matrix + input_offset``.
    mean_offset : ``m_0``, the prior-mean constant in original units (0 for a zero mean).
    output_scale : ``s_y``, the target scale.
    noise_var : ``sigma_n**2`` in original units (added for ``kind="observation"``).
    mean_function : callable ``X (m, d_in) -> (m,)`` or None.
    kernel : str
        ``"se"`` (default) or a Matérn kernel name (see :data:`affordance.gp.kernel.KERNELS`).
    """

    def __init__(
        self,
        U_train,
        L,
        alpha,
        signal_var: float,
        input_matrix,
        input_offset,
        mean_offset: float,
        output_scale: float,
        noise_var: float,
        mean_function=None,
        kernel: str = "se",
        systematic_rel: float = 0.0,
        input_warp=None,
    ):
        self.kernel = check_kernel(kernel)
        self._warp = check_warp(input_warp)
        self.systematic_rel = float(as_nonnegative("systematic_rel", systematic_rel))
        self._nu = MATERN_NU.get(self.kernel)  # None: the squared exponential
        U = np.ascontiguousarray(U_train, dtype=float)
        self.n_train, self.n_dims = U.shape
        self._A = np.ascontiguousarray(input_matrix, dtype=float)
        self._b = np.ascontiguousarray(input_offset, dtype=float)
        self.n_features_in = self._A.shape[0]
        scale = output_scale * signal_var
        self._U = U
        self._w = scale * np.asarray(alpha, dtype=float)
        self._L = np.asarray(L, dtype=float)
        self._scale = float(scale)
        self._B = scale * solve_triangular(self._L, np.eye(L.shape[0]), lower=True)
        self._Bt = np.ascontiguousarray(self._B.T)
        self._m0 = float(mean_offset)
        self._v0 = float(output_scale**2 * signal_var)
        self.noise_var = float(noise_var)
        self.mean_function = mean_function
        # 1-D scalar path: u = a * x + b with plain floats, training inputs as a flat array
        self._scalar = self.n_features_in == 1 and self.n_dims == 1
        self._a1 = float(self._A[0, 0]) if self._scalar else 0.0
        self._b1 = float(self._b[0]) if self._scalar else 0.0
        self._u1 = U[:, 0].copy() if self._scalar else None

    def predict_one(self, x, kind: str = "observation") -> tuple[float, float]:
        """``(mean, std)`` at one query point ``x`` (a float for one feature, else shape (d_in,)).

        Raises ``ValueError`` for a non-finite query or a wrong number of features.
        """
        if self._scalar and isinstance(x, (float, int)):
            xw = x if self._warp is None else float(np.interp(x, *self._warp))
            if self._warp is not None and not self._warp[0][0] <= x <= self._warp[0][-1]:
                xw = float(warp_inputs(np.array([[float(x)]]), self._warp)[0, 0])
            u = self._a1 * xw + self._b1
            if not math.isfinite(u):
                raise ValueError(f"x must be finite, got {x!r}")
            diff = self._u1 - u
            d2 = diff * diff
        else:
            xq = np.asarray(x, dtype=float).reshape(-1)
            if xq.size != self.n_features_in:
                raise ValueError(
                    f"x must have {self.n_features_in} feature(s), got shape {np.shape(x)}"
                )
            if not np.isfinite(xq).all():
                raise ValueError(f"x must be finite, got {xq!r}")
            xw = warp_inputs(xq[None, :], self._warp)[0]
            diff = self._U - (xw @ self._A + self._b)
            d2 = np.einsum("ij,ij->i", diff, diff)
        e = np.exp(-0.5 * d2) if self._nu is None else matern_of_distance(np.sqrt(d2), self._nu)
        mean = self._m0 + float(self._w @ e)
        if self.mean_function is not None:
            mean += float(self.mean_function(np.reshape(np.asarray(x, dtype=float), (1, -1)))[0])
        v = self._B @ e
        var = self._v0 - float(v @ v)
        if self.systematic_rel:
            var += (self.systematic_rel * mean) ** 2
        if kind == "observation":
            var += self.noise_var
        elif kind != "latent":
            _check_kind(kind)
        return mean, math.sqrt(var) if var > 0.0 else 0.0

    def predict_batch(
        self, X, return_std: bool = True, kind: str = "observation", chunk_size: int | None = None
    ):
        """Vectorized mean (and std) for ``X`` of shape (m, d_in), in chunks.

        ``chunk_size`` rows at a time (default: about 2e6 kernel entries per
        chunk, ~16 MB), so 1e5 x n queries never build an (m, n) matrix at once.
        Up to 64 training points the variance is ``v0 - |B e|^2`` with the cached
        ``B`` (one small matrix product, as :meth:`predict_one`); beyond, a
        triangular solve with ``L``.
        """
        _check_kind(kind)
        Xq = as_finite("X", X)
        if Xq.ndim == 1 and self.n_features_in == 1:
            Xq = Xq[:, None]
        if Xq.ndim != 2 or Xq.shape[1] != self.n_features_in:
            raise ValueError(f"X must have shape (m, {self.n_features_in}), got {np.shape(X)}")
        m = Xq.shape[0]
        if chunk_size is None:
            chunk_size = max(1, 2_000_000 // max(self.n_train, 1))
        mean = np.empty(m)
        var = np.empty(m) if return_std else None
        small = self.n_train <= _SMALL_N
        for start in range(0, m, chunk_size):
            sl = slice(start, min(m, start + chunk_size))
            E = self._kernel_rows(Xq[sl])
            mean[sl] = E @ self._w
            mean[sl] += self._m0
            if not return_std:
                continue
            if small:  # few training points: one (c, n) x (n, n) product with the cached B
                V = E @ self._Bt
            else:  # triangular solve: half the flops of E @ B.T for large n
                V = solve_triangular(self._L, E.T, lower=True, check_finite=False).T
                V *= self._scale
            np.subtract(self._v0, np.einsum("ij,ij->i", V, V), out=var[sl])
        if self.mean_function is not None:
            mean += np.asarray(self.mean_function(Xq), dtype=float).reshape(m)
        if not return_std:
            return mean
        if self.systematic_rel:
            var += (self.systematic_rel * mean) ** 2
        if kind == "observation":
            var += self.noise_var
        return mean, np.sqrt(np.maximum(var, 0.0))

    def _kernel_rows(self, Xq: np.ndarray) -> np.ndarray:
        """``kappa(|u - u_i|)`` for the rows of ``Xq`` (c, d_in) -> (c, n), in place for SE."""
        Xq = warp_inputs(Xq, self._warp)
        if self._scalar:
            u = Xq[:, 0] * self._a1
            u += self._b1
            D = np.subtract(u[:, None], self._u1[None, :])
            D *= D
        else:
            Uq = Xq @ self._A + self._b
            D = np.zeros((Uq.shape[0], self.n_train))
            for j in range(self.n_dims):
                diff = Uq[:, j, None] - self._U[None, :, j]
                diff *= diff
                D += diff
        if self._nu is not None:
            return matern_of_distance(np.sqrt(D, out=D), self._nu)
        D *= -0.5
        return np.exp(D, out=D)

    def lower_bound_one(self, x, k: float = 2.0, kind: str = "observation") -> float:
        """``mean - k * std`` at one point (the stability boundary of [Vina] Fig. 10)."""
        mean, std = self.predict_one(x, kind)
        return mean - float(as_nonnegative("k", k)) * std

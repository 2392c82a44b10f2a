"""Kernel choice and censored data on synthetic friction profiles: writes docs/GP_KERNELS.md.

Run: ``.venv/bin/python benchmarks/gp_kernel_study.py [--out docs/GP_KERNELS.md] [--seeds 3]``

For each profile (f_slip in N against the grasp position in m, the shapes of
issue 15's object suite: a step, a narrow strip, a sticker on a ramp, a smooth
curve, a dip, a ramp, a uniform object), each seed and each kernel, one
``SlipBoundGP`` (scikit-learn backend, constant mean, default restarts) is
fitted with the sigma_n search box as shipped ("auto") and with a sensor floor
(sigma_n >= 0.8 x the true noise std, what issue 15 item 4 provides). It
reports sigma_n, the length scale, the log marginal likelihood, the LOO log
predictive density and rms z, the dense-grid coverage of the latent 2-sigma
band against the truth, and which kernel each criterion picks
(:func:`affordance.gp.select_kernel`). A second table fits a high-friction
patch where the load ran out at F_max (censored) three ways: the censored
points dropped, treated as exact at F_max, and as censored (EP).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from affordance.dataset._io import atomic_write
from affordance.gp import KERNELS, SlipBoundGP, coverage, select_kernel

EDGE_M = 0.0005  # tanh edge half-width: ~1 mm from 12 % to 88 %


def _edge(x, at):
    return 0.5 * (1.0 + np.tanh((x - at) / EDGE_M))


def _sticker(x):
    return 25.0 * (0.5 + 2.5 * (x + 0.045) - 0.25 * (_edge(x, 0.03) - _edge(x, 0.05)))


#: name -> (poses (m), truth f(x) (N), noise std (N))
PROFILES = {
    "step 30 %": (np.linspace(-0.05, 0.05, 20), lambda x: 10.0 * (1 + 0.3 * _edge(x, 0.0)), 0.1),
    "strip 20 mm, -30 %": (
        np.linspace(-0.05, 0.05, 20),
        lambda x: 10.0 * (1 - 0.3 * (_edge(x, -0.01) - _edge(x, 0.01))),
        0.1,
    ),
    "sticker on a ramp (14 poses)": (np.linspace(-0.045, 0.12, 14), _sticker, 0.25),
    "smooth": (np.linspace(-0.05, 0.05, 14), lambda x: 10 + 20 * x + 3 * np.sin(60 * x), 0.1),
    "dip (Gaussian, 15 mm)": (
        np.linspace(-0.05, 0.05, 14),
        lambda x: 10 - 3 * np.exp(-0.5 * (x / 0.015) ** 2),
        0.1,
    ),
    "ramp": (np.linspace(-0.05, 0.05, 14), lambda x: 10 + 20 * x, 0.1),
    "uniform": (np.linspace(-0.05, 0.05, 14), lambda x: 10 + 0 * x, 0.1),
}


def _fit(x, y, kernel, floor, censored=None):
    bounds = "auto" if floor is None else (floor, 100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return SlipBoundGP(
            backend="sklearn", mean="constant", kernel=kernel, sigma_n_bounds=bounds
        ).fit(x[:, None], y, censored=censored)


def _band_coverage(gp, xd, truth):
    mean, std = gp.predict(xd[:, None], return_std=True)
    return coverage(truth, mean, std, k=2.0, side="two_sided")


def kernel_rows(seeds: int) -> list[str]:
    rows = []
    for name, (x, f, noise) in PROFILES.items():
        xd = np.linspace(x[0], x[-1], 801)
        for floor in (None, 0.8 * noise):
            for seed in range(seeds):
                y = f(x) + noise * np.random.default_rng(seed).standard_normal(x.size)
                cells = []
                for kernel in KERNELS:
                    gp = _fit(x, y, kernel, floor)
                    loo = gp.loo().summary
                    cov = _band_coverage(gp, xd, f(xd))
                    cells.append(
                        f"{gp.sigma_n_:.3g} / {1e3 * gp.length_scale_[0]:.3g} / "
                        f"{gp.log_marginal_likelihood_:.1f} / {loo.log_predictive_density:.1f}"
                        f" / {loo.rms_z:.2f} / {100 * cov:.0f}"
                    )
                picks = []
                for crit in ("loo", "bic"):
                    bounds = "auto" if floor is None else (floor, 100.0)
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        _, table = select_kernel(
                            x[:, None], y, criterion=crit, backend="sklearn",
                            mean="constant", sigma_n_bounds=bounds,
                        )  # fmt: skip
                    picks.append(table.chosen)
                fl = "auto" if floor is None else f"{floor:.2g}"
                rows.append(f"| {name} | {fl} | {seed} | " + " | ".join(cells + picks) + " |")
    return rows


def censored_rows(seeds: int) -> list[str]:
    """A rubber patch (20 N at its centre, 10 N elsewhere), the load runs out at 15 N."""
    x = np.linspace(-0.05, 0.05, 20)
    xd = np.linspace(-0.05, 0.05, 801)

    def truth(v):
        return 10.0 + 10.0 * np.exp(-0.5 * (v / 0.012) ** 2)

    f_max = 15.0
    rows = []
    for seed in range(seeds):
        y = truth(x) + 0.1 * np.random.default_rng(seed).standard_normal(x.size)
        codes = np.where(y > f_max, 1, 0)
        y_obs = np.where(codes == 1, f_max, y)
        keep = codes == 0
        fits = {
            "dropped": _fit(x[keep], y_obs[keep], "se", None),
            "as exact at F_max": _fit(x, y_obs, "se", None),
            "censored (EP)": _fit(x, y_obs, "se", None, censored=codes),
        }
        for how, gp in fits.items():
            m, s = gp.predict(x[codes == 1][:, None], return_std=True)
            cov = _band_coverage(gp, xd, truth(xd))
            rows.append(
                f"| {seed} | {int(codes.sum())} | {how} | {gp.sigma_n_:.3g} | "
                f"{1e3 * gp.length_scale_[0]:.3g} | {m.min():.2f} | {(m - 2 * s).min():.2f} | "
                f"{100 * cov:.0f} |"
            )
    return rows


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
        )
        dirty = subprocess.run(["git", "status", "--porcelain", "affordance"], capture_output=True)
        return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except OSError:
        return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/GP_KERNELS.md")
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    krows, crows = kernel_rows(args.seeds), censored_rows(args.seeds)
    head = " | ".join(KERNELS)
    text = "\n".join(
        [
            "# GP kernels and censored data on synthetic friction profiles",
            "",
            f"Written by `{' '.join(['.venv/bin/python', *sys.argv])}` at commit {_commit()} "
            f"({time.perf_counter() - t0:.0f} s). What the columns mean and how to read them:",
            "[GP.md](GP.md). Each kernel cell: sigma_n (N) / length scale (mm) / log marginal "
            "likelihood / LOO log predictive density (nats) / LOO rms z / coverage of the latent "
            "2-sigma band against the truth on 801 poses (%).",
            "",
            f"| profile | sigma_n floor (N) | seed | {head} | LOO picks | BIC picks |",
            "|" + "---|" * (5 + len(KERNELS)),
            *krows,
            "",
            "## No slip up to F_max = 15 N on a rubber patch (SE, 20 poses, 0.1 N noise)",
            "",
            "| seed | censored | fit | sigma_n (N) | length scale (mm) | min mean at the "
            "censored poses (N) | min latent 2-sigma bound there (N) | coverage (%) |",
            "|---|---|---|---|---|---|---|---|",
            *crows,
            "",
        ]
    )
    atomic_write(Path(args.out), text.encode())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Is the COM estimate's uncertainty honest? Coverage of the 95 % ellipse on simulated logs.

200 simulated logs (fixed seed) of the paper tray: random COM and load, 300 samples at 100 Hz,
force noise 0.05 N and torque noise 0.005 N m per component. Each log is estimated with the
``paper`` noise preset (R = 0.1 I, Q = 0.01 I) and with the ``calibrated`` default. In the observed
plane (x, y; f_com along z), the normalised estimation error squared ``NEES = e^T P^-1 e`` is
chi-square with 2 degrees of freedom when the covariance is honest: mean 2, and the 95 % ellipse
(NEES <= 5.99) holds the true COM 95 % of the time. A second set moves the load halfway through the
log (by 2-6 cm) to exercise the load-change test.

Usage::

    python benchmarks/bench_coverage.py [--n 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

CHI2_2_95 = 5.991464547107979


def coverage(tray, n: int, preset: str, moved: bool, seed: int) -> dict:
    """Coverage of ``n`` simulated logs estimated with a noise preset: ``inside_95`` (fraction),
    ``mean_nees``, ``median_axis_m`` (2-sigma semi-axis), ``median_error_m``, ``changes`` (load changes
    found), ``seconds`` (wall time of the estimates)."""
    from dmgplan.estimation.com import estimate_from_log
    from dmgplan.estimation.ftlog import GripperSamples, make_log
    from dmgplan.estimation.noise import noise_preset
    from dmgplan.estimation.simulate import SensorModel, simulate_tray_log

    rng = np.random.default_rng(seed)
    nees, axes, errs, changes = [], [], [], 0
    t0 = time.perf_counter()
    for _ in range(n):
        com = np.array([rng.uniform(-0.1, 0.12), rng.uniform(-0.07, 0.07), tray.mid_plane_z])
        m = float(rng.uniform(0.05, 0.4))
        kw = dict(sensor=SensorModel(noise_force=0.05, noise_torque=0.005))
        log = simulate_tray_log(tray, com, m, 300, seed=int(rng.integers(1 << 30)), **kw)
        if moved:  # the load slides to a new place halfway: the second half is the COM to find
            d = rng.uniform(0.02, 0.06) * np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a), 0.0])
            com2 = com + d
            log2 = simulate_tray_log(tray, com2, m, 300, seed=int(rng.integers(1 << 30)), **kw)
            h = 150
            log = make_log(log.t, *(GripperSamples(*(np.vstack([getattr(log, f"{c}{g}")[:h], getattr(log2, f"{c}{g}")[h:]])
                                                     for c in ("f", "tau", "p"))) for g in (1, 2)))
            com = com2
        est = estimate_from_log(log, tray, **noise_preset(preset).options())
        changes += est.load_change is not None
        e = (est.p_com - com)[:2]
        P = est.covariance[:2, :2]
        nees.append(float(e @ np.linalg.solve(P, e)))
        axes.append(float(est.ellipse_axes[0]))
        errs.append(float(np.linalg.norm(e)))
    dt = time.perf_counter() - t0
    nees = np.array(nees)
    return {"inside_95": float(np.mean(nees <= CHI2_2_95)), "mean_nees": float(np.mean(nees)),
            "median_axis_m": statistics.median(axes), "median_error_m": statistics.median(errs), "changes": changes,
            "seconds": dt}


def _run(tray, n, preset, moved: bool, seed: int) -> str:
    c = coverage(tray, n, preset, moved, seed)
    return (f"| {preset} | {'moved' if moved else 'static'} | {c['inside_95']:.1%} | {c['mean_nees']:.3g} | "
            f"{c['median_axis_m'] * 1e3:.3g} | {c['median_error_m'] * 1e3:.3g} | {c['changes']} | "
            f"{c['seconds'] / n * 1e3:.0f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200)
    args = ap.parse_args(argv)
    from dmgplan.model.tray import Tray

    tray = Tray.load()
    print("| noise | load | 95 % ellipse holds the truth | mean NEES (2 if honest) | 2-sigma semi-axis, median (mm) "
          "| error, median (mm) | load changes found | ms per log |")
    print("|---|---|---|---|---|---|---|---|")
    for moved in (False, True):
        for preset in ("paper", "calibrated"):
            print(_run(tray, args.n, preset, moved, seed=22 + moved), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

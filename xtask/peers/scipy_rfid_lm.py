"""Fit the recorded RSS readings of `cargo xtask peers rfid3d` with SciPy's
`least_squares(method="lm")` (MINPACK's lmder), for the side-by-side comparison with
`rfid_lm::Localiser::<3>` (the workspace test `peers`). Optional: the project never depends on
Python; run it from a venv outside the repository with numpy and scipy.

    cargo xtask peers rfid3d --out xtask/peers/data/rfid3d-readings.json
    python xtask/peers/scipy_rfid_lm.py xtask/peers/data/rfid3d-readings.json \
        > xtask/peers/figures/scipy_rfid_lm.json

For each layout and tag, two fits of (x, y, z) from the file's start point, unbounded:
`default` (SciPy's default tolerances, 1e-8) and `tight` (ftol = xtol = gtol = 1e-15, the
reference a fit cannot beat by much). Residuals are in units of sigma, as the crate's:
r_i = (P0 - 10 n log10(max(d_i, 1e-3 d0) / d0) - RSS_i) / sigma; cost = sum(r_i^2) / 2.
The time is the best of 3 passes over every tag of a layout, per solve.
"""
import json
import sys
import time

import numpy as np
import scipy
from scipy.optimize import least_squares

d = json.load(open(sys.argv[1]))
m = d["model"]
p0, d0, n, sigma = m["p0_dbm"], m["d0_m"], m["exponent"], m["sigma_db"]
x0 = np.asarray(d["start"], dtype=float)


def fit(readers, rss, tol):
    def residuals(x):
        dist = np.maximum(np.linalg.norm(x - readers, axis=1), 1e-3 * d0)
        return (p0 - 10 * n * np.log10(dist / d0) - rss) / sigma

    def jacobian(x):
        diff = x - readers
        d2 = np.maximum((diff**2).sum(axis=1), (1e-3 * d0) ** 2)
        return (-10 * n / (np.log(10) * sigma * d2))[:, None] * diff

    kw = {} if tol is None else dict(ftol=tol, xtol=tol, gtol=tol)
    return least_squares(residuals, x0, jac=jacobian, method="lm", **kw)


out = {
    "about": "SciPy least_squares(method='lm') on xtask/peers/data/rfid3d-readings.json; made by xtask/peers/scipy_rfid_lm.py",
    "scipy": scipy.__version__,
    "numpy": np.__version__,
    "layouts": [],
}
for lay in d["layouts"]:
    readers = np.asarray(lay["readers"], dtype=float)
    tags = [(np.asarray(t["truth"]), np.asarray(t["rss"])) for t in lay["tags"]]
    entry = {"name": lay["name"]}
    for label, tol in (("default", None), ("tight", 1e-15)):
        fits = [fit(readers, rss, tol) for _, rss in tags]
        err = np.array([np.linalg.norm(r.x - truth) for r, (truth, _) in zip(fits, tags)])
        entry[label] = {
            "x": [[float(v) for v in r.x] for r in fits],
            "cost": [float(r.cost) for r in fits],
            "gradient_inf": [float(np.abs(r.jac.T @ r.fun).max()) for r in fits],
            "rmse_m": float(np.sqrt((err**2).mean())),
            "above_readers": int(sum(r.x[2] > readers[0, 2] for r in fits)),
        }
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        for _, rss in tags:
            fit(readers, rss, None)
        best = min(best, (time.perf_counter() - t) / len(tags))
    entry["seconds_per_solve"] = best
    out["layouts"].append(entry)
    print(
        f"{lay['name']} readers: RMSE {entry['default']['rmse_m']:.3f} m (tight {entry['tight']['rmse_m']:.3f}), "
        f"{entry['default']['above_readers']} above the readers, {best * 1e3:.3f} ms a solve",
        file=sys.stderr,
    )
json.dump(out, sys.stdout)

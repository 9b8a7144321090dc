"""Solve a `imss plan --export` instance with SciPy's `milp` (HiGHS), for the
side-by-side comparison with `imss plan --instance`. Optional: the project never
depends on Python; run it from a venv with numpy and scipy.

    python xtask/peers/scipy_milp.py room.json
"""
import json
import sys
import time

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import lil_matrix

d = json.load(open(sys.argv[1]))
n, m = len(d["covers"]), d["targets"]
groups = d.get("conflicts", [])
A = lil_matrix((m + len(groups), n))
for s, c in enumerate(d["covers"]):
    for t in c:
        A[t, s] = 1
for g, grp in enumerate(groups):
    for s in grp:
        A[m + g, s] = 1
k = d["demand"]
demand = np.full(m, k) if isinstance(k, int) else np.asarray(k, dtype=float)
lo = np.r_[demand, np.full(len(groups), -np.inf)]
hi = np.r_[np.full(m, np.inf), np.ones(len(groups))]
cost = np.asarray(d.get("cost") or np.ones(n), dtype=float)
best = float("inf")
for _ in range(5):
    t = time.perf_counter()
    r = milp(cost, constraints=LinearConstraint(A.tocsr(), lo, hi), integrality=np.ones(n), bounds=Bounds(0, 1))
    best = min(best, time.perf_counter() - t)
print(json.dumps({"status": int(r.status), "objective": r.fun, "seconds_best_of_5": best}))

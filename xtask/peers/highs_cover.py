"""Solve the scaling family's covering instances (`cargo xtask peers coverage --out DIR`) with
HiGHS through highspy, one thread, for the side-by-side comparison with coverage-ilp's own
solver (claim `coverage.solver.highs`). Optional: the project never depends on Python; run it
from a venv with highspy.

    python xtask/peers/highs_cover.py DIR > xtask/peers/figures/highs_cover.json
"""
import json
import pathlib
import sys
import time

import highspy
import numpy as np

LIMIT = 120.0
FAMILY = [(w, t, k) for w in (5, 7, 10, 14) for t in (1, 2) for k in (1, 2)]


def relaxation(d):
    """The instance `d` (an instance file's JSON) as HiGHS's model with `0 <= x <= 1`: the
    covering rows, the mount groups' rows, one thread, quiet; and its number of candidates."""
    n, m = len(d["covers"]), d["targets"]
    k = d["demand"]
    demand = [k] * m if isinstance(k, int) else list(k)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    inf = highspy.kHighsInf
    h.addVars(n, np.zeros(n), np.ones(n))
    h.changeColsCost(n, np.arange(n, dtype=np.int32), np.asarray(d.get("cost") or [1.0] * n, dtype=float))
    rows = [[] for _ in range(m)]
    for s, c in enumerate(d["covers"]):
        for t in c:
            rows[t].append(s)
    for t in range(m):
        idx = np.asarray(rows[t], dtype=np.int32)
        h.addRow(float(demand[t]), inf, len(idx), idx, np.ones(len(idx)))
    for g in d.get("conflicts", []):
        idx = np.asarray(g, dtype=np.int32)
        h.addRow(-inf, 1.0, len(idx), idx, np.ones(len(idx)))
    return h, n


def solve(d):
    h, n = relaxation(d)
    h.setOptionValue("time_limit", LIMIT)
    h.setOptionValue("mip_rel_gap", 0.0)
    h.changeColsIntegrality(n, np.arange(n, dtype=np.int32), np.full(n, highspy.HighsVarType.kInteger))
    start = time.perf_counter()
    h.run()
    seconds = time.perf_counter() - start
    info = h.getInfo()
    return {
        "candidates": n,
        "targets": d["targets"],
        "status": h.modelStatusToString(h.getModelStatus()),
        "objective": info.objective_function_value,
        "bound": info.mip_dual_bound,
        "seconds": seconds,
    }


if __name__ == "__main__":
    folder = pathlib.Path(sys.argv[1])
    runs = []
    for w, t, k in FAMILY:
        name = f"scaling-{w}-{t}-{k}"
        d = json.load(open(folder / f"{name}.json"))
        runs.append({"name": name, **solve(d)})
        print(name, runs[-1], file=sys.stderr)
    print(json.dumps({
        "about": "HiGHS on the scaling family's covering instances (cargo xtask peers coverage), one thread, "
        "mip_rel_gap 0; made by xtask/peers/highs_cover.py on the project's 2-core machine",
        "highs": highspy.Highs().version(),
        "time_limit": LIMIT,
        "instances": runs,
    }, indent=1))

"""How many nodes an LP-based branch and bound needs on a scaling-family instance, by branching
rule: a measurement for coverage-ilp's own solver (`Backend::SetCover`), whose bounds are
Lagrangian and whose branching is on the averaged subgradient solution. Optional: the project
never depends on Python; run it from a venv with highspy (`pip install highspy==1.16.1`).

Each node's bound is HiGHS's LP (warm-started from the last basis); the search is depth first,
the candidate in first; the optimum from `figures/highs_cover.json` is given as the incumbent,
so that every rule measures the same thing, the proof; reduced-cost fixing from the LP's duals
against it. The rules: the most fractional LP value; strong branching (both children's LPs,
score the product of the two gains) on the `STRONG` most fractional; strong branching down to
depth `DEPTH`, the most fractional below. Each rule runs in a process of its own, one thread.

    cargo xtask peers coverage --out /tmp/scaling
    python xtask/peers/lp_branching.py /tmp/scaling scaling-10-2-1 > xtask/peers/figures/lp_branching.json
"""
import json
import multiprocessing
import pathlib
import sys
import time

import highspy
import numpy as np

LIMIT = 150.0
STRONG = 8
DEPTH = 6
RULES = ["most_fractional", "strong", f"strong_to_depth_{DEPTH}"]


def model(d):
    n, m = len(d["covers"]), d["targets"]
    k = d["demand"]
    demand = [k] * m if isinstance(k, int) else list(k)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    inf = highspy.kHighsInf
    h.addVars(n, np.zeros(n), np.ones(n))
    cols = np.arange(n, dtype=np.int32)
    h.changeColsCost(n, cols, np.asarray(d.get("cost") or [1.0] * n, dtype=float))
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
    return h, n, cols


def lp(h, n, cols, lo, hi):
    h.changeColsBounds(n, cols, lo, hi)
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None, None, None
    sol = h.getSolution()
    return h.getInfo().objective_function_value, np.array(sol.col_value), np.array(sol.col_dual)


def search(args):
    path, optimum, rule = args
    h, n, cols = model(json.load(open(path)))
    prune = optimum - 1 + 1e-6  # integral costs: a node below the optimum must reach optimum - 1
    stack = [(np.zeros(n), np.ones(n), 0)]
    nodes = lps = 0
    start = time.perf_counter()
    proven = True
    while stack:
        if time.perf_counter() - start > LIMIT:
            proven = False
            break
        lo, hi, depth = stack.pop()
        z, x, rc = lp(h, n, cols, lo, hi)
        nodes += 1
        lps += 1
        if z is None or z > prune:
            continue
        lo, hi = lo.copy(), hi.copy()
        free = hi > lo
        hi[free & (rc > 0) & (z + rc > prune)] = 0
        lo[free & (rc < 0) & (z - rc > prune)] = 1
        frac = np.minimum(x - np.floor(x), np.ceil(x) - x)
        fractional = [j for j in np.argsort(-frac, kind="stable") if frac[j] > 1e-6]
        if not fractional:
            continue  # an integral LP optimum below the prune threshold: a cheaper plan
        strong = rule == "strong" or (rule.startswith("strong_to_depth") and depth < DEPTH)
        pick = fractional[0]
        if strong:
            best = -1.0
            for j in fractional[:STRONG]:
                gains = []
                for bound in (0, 1):
                    l2, h2 = lo.copy(), hi.copy()
                    l2[j] = h2[j] = bound
                    zc, _, _ = lp(h, n, cols, l2, h2)
                    lps += 1
                    gains.append(max((1e9 if zc is None else zc) - z, 1e-6))
                if gains[0] * gains[1] > best:
                    best, pick = gains[0] * gains[1], j
        down_lo, down_hi = lo.copy(), hi.copy()
        down_hi[pick] = 0
        up_lo, up_hi = lo.copy(), hi.copy()
        up_lo[pick] = 1
        stack.append((down_lo, down_hi, depth + 1))
        stack.append((up_lo, up_hi, depth + 1))
    seconds = time.perf_counter() - start
    return {"rule": rule, "nodes": nodes, "lps": lps, "seconds": seconds, "proven": proven}


folder, name = pathlib.Path(sys.argv[1]), sys.argv[2]
figures = json.load(open(pathlib.Path(__file__).parent / "figures" / "highs_cover.json"))
optimum = next(r["objective"] for r in figures["instances"] if r["name"] == name)
with multiprocessing.Pool(2) as pool:
    runs = pool.map(search, [(folder / f"{name}.json", optimum, r) for r in RULES])
print(json.dumps({
    "about": "nodes and LPs of an LP-based branch and bound (HiGHS's LP at every node, depth first, "
    "the optimum given as the incumbent, reduced-cost fixing) by branching rule; made by "
    "xtask/peers/lp_branching.py on the project's 2-core machine",
    "highs": highspy.Highs().version(),
    "instance": name,
    "optimum": optimum,
    "time_limit": LIMIT,
    "strong_candidates": STRONG,
    "runs": runs,
}, indent=1))

"""How many nodes an LP-based branch and bound needs on a scaling-family instance, by branching
rule: a measurement for coverage-ilp's own solver (`Backend::SetCover`), whose bounds are
Lagrangian and whose branching is on the averaged subgradient solution. Optional: the project
never depends on Python; run it from a venv with highspy (`pip install highspy==1.16.1`).

Each node's bound is HiGHS's LP (warm-started from the last basis); the search is depth first,
the candidate in first; the optimum from `figures/highs_cover.json` is given as the incumbent,
so that every rule measures the same thing, the proof; reduced-cost fixing from the LP's duals
against it. The rules: the most fractional LP value; strong branching (both children's LPs,
score the product of the two gains) on the `STRONG` most fractional; strong branching down to
depth `DEPTH`, the most fractional below; reliability branching (Achterberg, Koch & Martin
2005): among the `STRONG` most fractional, strong branching on a candidate whose pseudo-costs
(the bound's gain per unit of the value moved, averaged over the children seen, strong
branching's included) rest on fewer than `RELIABLE` observations either way, the product of
its pseudo-cost estimates otherwise. Each rule runs in a process of its own, one thread; the
times are Python's with HiGHS's LP, the node and LP counts the measure.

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

from highs_cover import relaxation

LIMIT = 150.0
STRONG = 8
DEPTH = 6
RELIABLE = 2
RULES = ["most_fractional", "strong", f"strong_to_depth_{DEPTH}", f"reliability_{RELIABLE}"]


def model(d):
    """HiGHS's LP relaxation of `d` (`highs_cover.relaxation`), its size and its column indices."""
    h, n = relaxation(d)
    return h, n, np.arange(n, dtype=np.int32)


def fixed(lo, hi, j, side):
    """The bounds `lo, hi` with candidate `j` fixed to `side` (0 or 1)."""
    lo, hi = lo.copy(), hi.copy()
    lo[j] = hi[j] = side
    return lo, hi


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
    # Pseudo-costs per candidate, down (0) and up (1): gains summed, and their count.
    gain, seen = np.zeros((2, n)), np.zeros((2, n))

    def observe(j, side, z_child, z, x_j):
        if z_child is not None:
            moved = x_j if side == 0 else 1 - x_j
            gain[side, j] += (z_child - z) / max(moved, 1e-6)
            seen[side, j] += 1

    stack = [(np.zeros(n), np.ones(n), 0, None)]
    nodes = lps = 0
    start = time.perf_counter()
    proven = True
    while stack:
        if time.perf_counter() - start > LIMIT:
            proven = False
            break
        lo, hi, depth, parent = stack.pop()
        z, x, rc = lp(h, n, cols, lo, hi)
        nodes += 1
        lps += 1
        if parent is not None:
            observe(*parent[:2], z, *parent[2:])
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
        reliability = rule.startswith("reliability")
        pick = fractional[0]
        if strong or reliability:
            best = -1.0
            for j in fractional[:STRONG]:
                if reliability and seen[:, j].min() >= RELIABLE:
                    down = gain[0, j] / seen[0, j] * x[j]
                    up = gain[1, j] / seen[1, j] * (1 - x[j])
                    score = max(down, 1e-6) * max(up, 1e-6)
                else:
                    gains = []
                    for side in (0, 1):
                        zc, _, _ = lp(h, n, cols, *fixed(lo, hi, j, side))
                        lps += 1
                        observe(j, side, zc, z, x[j])
                        gains.append(max((1e9 if zc is None else zc) - z, 1e-6))
                    score = gains[0] * gains[1]
                if score > best:
                    best, pick = score, j
        for side in (0, 1):
            stack.append((*fixed(lo, hi, pick, side), depth + 1, (pick, side, z, x[pick])))
    seconds = time.perf_counter() - start
    return {"rule": rule, "nodes": nodes, "lps": lps, "seconds": seconds, "proven": proven}


def children(path, count=30):
    """A child's LP re-solved from its parent's basis: HiGHS's dual simplex iterations and
    seconds for both children of the root's `count` most fractional candidates (the root's
    basis restored before each)."""
    h, n, cols = model(json.load(open(path)))
    lo, hi = np.zeros(n), np.ones(n)
    z, x, _ = lp(h, n, cols, lo, hi)
    frac = np.minimum(x - np.floor(x), np.ceil(x) - x)
    iterations, seconds = [], []
    for j in [j for j in np.argsort(-frac, kind="stable") if frac[j] > 1e-6][:count]:
        for side in (0, 1):
            lp(h, n, cols, lo, hi)
            h.changeColsBounds(n, cols, *fixed(lo, hi, j, side))
            start = time.perf_counter()
            h.run()
            seconds.append(time.perf_counter() - start)
            iterations.append(h.getInfo().simplex_iteration_count)
    return {"root_lp": z, "children": len(seconds), "iterations_median": float(np.median(iterations)),
            "iterations_p90": float(np.percentile(iterations, 90)), "seconds_median": float(np.median(seconds)),
            "seconds_p90": float(np.percentile(seconds, 90))}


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
    "reliable_after": RELIABLE,
    "runs": runs,
    "child_resolve": children(folder / f"{name}.json"),
}, indent=1))

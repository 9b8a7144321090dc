"""Quantiles of the chi-square distribution from SciPy (scipy.stats.chi2.ppf), for the test
`consistency::chi_square_quantiles_equal_scipys` of gmphd (its NEES/NIS bands). Optional: the
project never depends on Python.

    /tmp/peers/bin/python xtask/peers/scipy_chi2.py > crates/gmphd/tests/data/scipy-chi2.json
"""
import json
import sys

import scipy
from scipy.stats import chi2

cases = [(p, k) for k in (1, 2, 3, 4, 6, 10, 40, 100, 400, 2000) for p in (0.001, 0.025, 0.5, 0.975, 0.999)]
json.dump({"scipy": scipy.__version__,
           "quantiles": [{"p": p, "dof": k, "x": float(chi2.ppf(p, k))} for p, k in cases]}, sys.stdout)
sys.stdout.write("\n")

"""scikit-learn on the data set of `imss quality --export set.csv`, on the same folds,
for the side-by-side comparison with `imss quality --csv set.csv`. Optional: the project
never depends on Python; run it from a venv with numpy and scikit-learn.

    python xtask/peers/sklearn_mlp.py set.csv
"""
import sys
import time
import warnings

import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.linear_model import Ridge
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

warnings.filterwarnings("ignore")
names = open(sys.argv[1]).readline().strip().split(",")
d = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
fold, y = d[:, names.index("fold")].astype(int), d[:, names.index("qi")]
X = d[:, [i for i, n in enumerate(names) if n not in ("fold", "group", "qi", "spread", "raters")]]


def mlp(**kw):
    net = MLPRegressor(hidden_layer_sizes=(8,), activation="tanh", alpha=1e-2, max_iter=2000, random_state=0, **kw)
    return TransformedTargetRegressor(make_pipeline(StandardScaler(), net), transformer=StandardScaler())


configs = {
    "MLPRegressor(8 tanh, lbfgs)": lambda: mlp(solver="lbfgs"),
    "MLPRegressor(8 tanh, adam)": lambda: mlp(solver="adam", learning_rate_init=0.01),
    "MLPRegressor(8 tanh, adam, early stopping)": lambda: mlp(solver="adam", learning_rate_init=0.01, early_stopping=True),
    "Ridge(1e-3)": lambda: make_pipeline(StandardScaler(), Ridge(alpha=1e-3)),
}
for name, make in configs.items():
    best = None
    for _ in range(3):
        pred, spent = np.zeros_like(y), 0.0
        for f in sorted(set(fold)):
            tr, te = fold != f, fold == f
            m = make()
            t = time.perf_counter()
            m.fit(X[tr], y[tr])
            spent += time.perf_counter() - t
            pred[te] = m.predict(X[te])
        run = (np.sqrt(np.mean((pred - y) ** 2)), np.corrcoef(pred, y)[0, 1], spent)
        best = run if best is None or run[2] < best[2] else best
    print(f"{name}: CV RMSE {best[0]:.4f}, Pearson {best[1]:.4f}, fit time over the folds {best[2]:.3f} s")

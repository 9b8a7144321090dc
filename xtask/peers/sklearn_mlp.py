"""scikit-learn's MLPRegressor (and ridge) on the quality sets of `cargo xtask peers quality`,
on each file's own folds, for the side-by-side comparison with imss's quality index (the
claims `fdv.nn.sklearn_*`). Optional: the project never depends on Python; run it from a venv
with numpy and scikit-learn.

    python xtask/peers/sklearn_mlp.py xtask/peers/data/quality-*.csv > xtask/peers/figures/sklearn_mlp.json

It also reads any CSV of `imss quality --export` (columns `fold`, `group`, `qi`, optional
`spread` and `raters`, the rest factors). Every configuration sees the factors standardised on
the training folds and the target standardised the same way, as imss's network does.
"""
import csv
import json
import sys
import time
import warnings

import numpy as np
import sklearn
from sklearn.compose import TransformedTargetRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import Ridge
from sklearn.model_selection import GridSearchCV, GroupKFold
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

warnings.filterwarnings("ignore", category=ConvergenceWarning)
NOT_FACTORS = ("fold", "group", "qi", "spread", "raters")


def read(path):
    with open(path, newline="", encoding="utf-8-sig") as f:
        rows = list(csv.reader(f))
    names, rows = rows[0], [r for r in rows[1:] if r]
    col = {n: i for i, n in enumerate(names)}
    factors = [i for i, n in enumerate(names) if n not in NOT_FACTORS]
    x = np.array([[float(r[i]) for i in factors] for r in rows])
    y = np.array([float(r[col["qi"]]) for r in rows])
    fold = np.array([int(r[col["fold"]]) for r in rows])
    ids = {}
    group = np.array([ids.setdefault(r[col["group"]], len(ids)) for r in rows])
    return x, y, fold, group


def scaled(model):
    return TransformedTargetRegressor(make_pipeline(StandardScaler(), model), transformer=StandardScaler())


def mlp(**kw):
    return MLPRegressor(max_iter=2000, random_state=0, **kw)


def tuned():
    # The careful user's MLP: hidden units and L2 chosen by an inner grouped 5-fold CV on the
    # training folds only (L-BFGS, tanh), as imss's model search chooses inside each fold.
    grid = {
        "regressor__mlpregressor__hidden_layer_sizes": [(2,), (4,), (8,), (16,)],
        "regressor__mlpregressor__alpha": [1e-3, 1e-2, 1e-1, 1.0, 10.0],
    }
    base = scaled(mlp(solver="lbfgs", activation="tanh"))
    return GridSearchCV(base, grid, cv=GroupKFold(n_splits=5), scoring="neg_root_mean_squared_error")


CONFIGS = {
    "MLPRegressor(8 tanh, lbfgs, alpha 1)": lambda: scaled(mlp(hidden_layer_sizes=(8,), activation="tanh", solver="lbfgs", alpha=1.0)),
    "MLPRegressor(lbfgs, tanh; units and alpha by inner grouped 5-fold CV)": tuned,
    "MLPRegressor() defaults (100 relu, adam, alpha 1e-4)": lambda: scaled(mlp()),
    "Ridge(1e-3)": lambda: scaled(Ridge(alpha=1e-3)),
}


def run(path):
    x, y, fold, group = read(path)
    out = {"file": path.rsplit("/", 1)[-1], "items": len(y), "factors": x.shape[1], "folds": int(fold.max()) + 1,
           "configs": {}}
    for name, make in CONFIGS.items():
        pred, spent, chosen = np.zeros_like(y), 0.0, []
        for f in range(int(fold.max()) + 1):
            tr, te = fold != f, fold == f
            model = make()
            start = time.perf_counter()
            if isinstance(model, GridSearchCV):
                model.fit(x[tr], y[tr], groups=group[tr])
                p = model.best_params_
                chosen.append({"hidden": list(p["regressor__mlpregressor__hidden_layer_sizes"]),
                               "alpha": p["regressor__mlpregressor__alpha"]})
            else:
                model.fit(x[tr], y[tr])
            spent += time.perf_counter() - start
            pred[te] = model.predict(x[te])
        entry = {"rmse": float(np.sqrt(np.mean((pred - y) ** 2))), "pearson": float(np.corrcoef(pred, y)[0, 1]),
                 "fit_seconds": spent, "predictions": [float(v) for v in pred]}
        if chosen:
            entry["chosen"] = chosen
        out["configs"][name] = entry
        print(f"{out['file']}: {name}: RMSE {entry['rmse']:.4f}, Pearson {entry['pearson']:.4f}, {spent:.2f} s",
              file=sys.stderr)
    return out


print(json.dumps({"sklearn": sklearn.__version__, "numpy": np.__version__, "sets": [run(p) for p in sys.argv[1:]]},
                 indent=1))

"""Stone Soup 1.9.1's GM-PHD on a detector's boxes in the MOTChallenge layout, for the claims
`gmphd.coasting.*` (`imss track --mot-det` on the same detections). Optional: the project never
depends on Python; run it from a venv outside the repository:

    /tmp/peers/bin/pip install stonesoup==1.9.1
    /tmp/peers/bin/python xtask/peers/stonesoup_mot.py xtask/data/mot-people/det.txt \
        > xtask/data/mot-people/stonesoup-res.txt

The filter is Stone Soup's own (PHDUpdater, GaussianMixtureHypothesiser with a Mahalanobis
gate, GaussianMixtureReducer), on the same model as imss's pixel defaults (gmphd::ImageModel):
the bottom centre of each box, constant velocity with white acceleration sigma_a = 400 px/s^2,
sigma_z = 10 px, p_D = 0.7, p_S = 0.99, 1 false detection per frame uniform over the
detections' extent padded by 5 sigma_z, gate chi^2(0.999, 2) = 13.8, prune 1e-5, merge 4, at
most 100 components, extraction weight 0.5. Stone Soup has no measurement-driven birth: its
birth is static, one broad Gaussian over the extent (the tutorials' way), of weight
BIRTH_WEIGHT. Its tracks are its tags, output at every extraction (no confirmation, no
coasting); each box takes the size of the detection nearest its estimate within 3 sigma_z
(half old, half new), as imss does. Frames count from 1 and run to the last detection's.
"""
import datetime
import sys

import numpy as np

from stonesoup.hypothesiser.distance import DistanceHypothesiser
from stonesoup.hypothesiser.gaussianmixture import GaussianMixtureHypothesiser
from stonesoup.measures import Mahalanobis
from stonesoup.mixturereducer.gaussianmixture import GaussianMixtureReducer
from stonesoup.models.measurement.linear import LinearGaussian
from stonesoup.models.transition.linear import CombinedLinearGaussianTransitionModel, ConstantVelocity
from stonesoup.predictor.kalman import KalmanPredictor
from stonesoup.types.detection import Detection
from stonesoup.types.state import TaggedWeightedGaussianState
from stonesoup.updater.kalman import KalmanUpdater
from stonesoup.updater.pointprocess import PHDUpdater

FRAME_RATE = 25.0
SIGMA_A, SIGMA_Z, P_D, P_S, CLUTTER = 400.0, 10.0, 0.7, 0.99, 1.0
BIRTH_WEIGHT = 0.25
GATE = 13.815510557964274


def read(path):
    rows = []
    for line in open(path):
        f = line.strip().split(",")
        if len(f) >= 7:
            rows.append((int(float(f[0])), float(f[2]), float(f[3]), float(f[4]), float(f[5])))
    return rows


def main():
    rows = read(sys.argv[1])
    last = max(r[0] for r in rows)
    feet = np.array([(l + w / 2, t + h) for _, l, t, w, h in rows])
    lo, hi = feet.min(axis=0) - 5 * SIGMA_Z, feet.max(axis=0) + 5 * SIGMA_Z
    area = float(np.prod(hi - lo))
    # Stone Soup's ConstantVelocity takes the noise diffusion coefficient q of a continuous
    # white acceleration; q = sigma_a^2 dt matches the discrete model's variance per frame.
    dt = 1.0 / FRAME_RATE
    q = SIGMA_A**2 * dt
    transition = CombinedLinearGaussianTransitionModel([ConstantVelocity(q), ConstantVelocity(q)])
    mm = LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=np.eye(2) * SIGMA_Z**2)
    predictor = KalmanPredictor(transition)
    kupdater = KalmanUpdater(mm)
    updater = PHDUpdater(kupdater, clutter_spatial_density=CLUTTER / area, prob_detection=P_D,
                         prob_survival=P_S)
    hyp = GaussianMixtureHypothesiser(
        DistanceHypothesiser(predictor, kupdater, Mahalanobis(), missed_distance=np.sqrt(GATE)),
        order_by_detection=True)
    reducer = GaussianMixtureReducer(prune_threshold=1e-5, merge_threshold=4.0, max_number_components=100)
    centre = (lo + hi) / 2
    birth_mean = np.array([[centre[0]], [0.0], [centre[1]], [0.0]])
    birth_cov = np.diag([((hi - lo)[0] / 2) ** 2, 200.0**2, ((hi - lo)[1] / 2) ** 2, 200.0**2])
    t0 = datetime.datetime(2000, 1, 1)
    by_frame = {}
    for r in rows:
        by_frame.setdefault(r[0], []).append(r)
    mixture, numbers, sizes = [], {}, {}
    out = []
    for frame in range(1, last + 1):
        now = t0 + datetime.timedelta(seconds=(frame - 1) * dt)
        dets = by_frame.get(frame, [])
        detections = [Detection(np.array([[l + w / 2], [t + h]]), timestamp=now, measurement_model=mm)
                      for _, l, t, w, h in dets]
        comps = list(mixture) + [TaggedWeightedGaussianState(birth_mean, birth_cov, weight=BIRTH_WEIGHT,
                                                              tag="birth", timestamp=now)]
        mixture = reducer.reduce(updater.update(hyp.hypothesise(comps, detections, now)).components)
        for c in mixture:
            if c.weight <= 0.5 or c.tag == "birth":
                continue
            n = numbers.setdefault(c.tag, len(numbers) + 1)
            x, y = float(c.state_vector[0, 0]), float(c.state_vector[2, 0])
            near = sorted(((np.hypot(l + w / 2 - x, t + h - y), w, h) for _, l, t, w, h in dets))
            if near and (near[0][0] <= 3 * SIGMA_Z or n not in sizes):
                w, h = near[0][1], near[0][2]
                ow, oh = sizes.get(n, (w, h))
                sizes[n] = ((ow + w) / 2, (oh + h) / 2)
            if n not in sizes:
                continue
            w, h = sizes[n]
            for _ in range(int(round(float(c.weight)))):
                out.append((frame, n, x - w / 2, y - h, w, h, min(1.0, float(c.weight))))
    for frame, n, l, t, w, h, conf in sorted(out):
        print(f"{frame},{n},{l:.2f},{t:.2f},{w:.2f},{h:.2f},{conf:.4f},-1,-1,-1")


if __name__ == "__main__":
    main()

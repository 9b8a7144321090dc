"""Score generated tracking sequences with py-motmetrics and TrackEval, for the fixture of
`gmphd::metrics` (CLEAR MOT, IDF1, HOTA) that the test `mot_metrics_equal_the_peers` and the
claims `gmphd.metrics.*` check to 1e-9. Optional: the project never depends on Python; run it
from a venv outside the repository:

    python3 -m venv /tmp/peers
    /tmp/peers/bin/pip install motmetrics==1.4.0 trackeval==1.3.0
    /tmp/peers/bin/python xtask/peers/mot_metrics.py > crates/gmphd/tests/data/mot-peers.json
    /tmp/peers/bin/python xtask/peers/mot_metrics.py --timing   # the peers' time, for the benchmark's size

The sequences (seeded, so the file is the same on every run with the same peers) cover the
cases where metric implementations differ: targets that cross and swap ids, tracks that drop
out and come back under the same or a new id, one track id passing from one target to another,
false and duplicated tracks, frames with no truth, no tracks or neither, a truth id that leaves
and returns, and crowds of points and of boxes with noise, misses and swaps.

Each sequence is scored on its own. Points: TrackEval's Euclidean similarity
`s = max(0, 1 - d / zero_distance)` and py-motmetrics' `norm2squared_matrix` with
`max_d2 = (zero_distance / 2)^2` (the distance at s = 0.5), its square root as the distance.
Boxes (MOTChallenge's left, top, width, height): TrackEval's `_calculate_box_ious` and
py-motmetrics' `iou_matrix(max_iou = 0.5)`. Both at TrackEval's default threshold 0.5.

TrackEval is given its `eval_sequence` input directly (ids made contiguous in sorted order, as
its MOTChallenge reader does); py-motmetrics one `MOTAccumulator.update` per frame.

motmetrics 1.4.0 calls `np.asfarray`, which NumPy 2 removed and TrackEval 1.3.0 needs NumPy 2:
the script puts it back as `np.asarray(a, dtype=float)`, its NumPy 1 meaning.
"""
import json
import sys

import numpy as np

if not hasattr(np, "asfarray"):
    np.asfarray = lambda a: np.asarray(a, dtype=float)

import motmetrics as mm  # noqa: E402
import trackeval  # noqa: E402
from trackeval.datasets._base_dataset import _BaseDataset  # noqa: E402

THRESHOLD = 0.5
ZERO_DISTANCE = 2.0


# ---------------------------------------------------------------- sequences


def walk(rng, n, frames, start_scale=10.0, step=0.3):
    pos = rng.uniform(-start_scale, start_scale, size=(n, 2))
    vel = rng.normal(0.0, step, size=(n, 2))
    out = []
    for _ in range(frames):
        out.append(pos.copy())
        vel += rng.normal(0.0, 0.05, size=(n, 2))
        pos = pos + vel
    return out


def crossing(rng):
    frames = []
    for k in range(40):
        t = k / 39.0
        a = np.array([-5.0 + 10.0 * t, 0.02 * k])
        b = np.array([5.0 - 10.0 * t, 0.03 * k])
        c = np.array([0.5 * np.sin(0.2 * k), -4.0 + 8.0 * t])
        truth = [(11, a), (12, b), (13, c)]
        # The tracker swaps a's and b's ids where they cross, and c's at frame 25.
        ia, ib = (101, 102) if k < 20 else (102, 101)
        ic = 103 if k < 25 else 104
        noise = lambda: rng.normal(0.0, 0.15, 2)  # noqa: E731
        tracks = [(ia, a + noise()), (ib, b + noise()), (ic, c + noise())]
        frames.append((truth, tracks))
    return frames


def gaps(rng):
    paths = walk(rng, 4, 50)
    frames = []
    for k, p in enumerate(paths):
        truth = [(i + 1, p[i]) for i in range(4)]
        tracks = []
        for i in range(4):
            if i == 0 and 10 <= k < 16:
                continue  # dropped, back under the same id
            if i == 1 and 20 <= k < 23:
                continue  # dropped, back under a new id
            tid = 50 + i if not (i == 1 and k >= 23) else 60
            if i == 2 and k % 7 == 3:
                continue  # one-frame gaps
            tracks.append((tid, p[i] + rng.normal(0.0, 0.3, 2)))
        frames.append((truth, tracks))
    return frames


def transfer(rng):
    paths = walk(rng, 3, 40, start_scale=3.0)
    frames = []
    for k, p in enumerate(paths):
        truth = [(7, p[0]), (8, p[1]), (9, p[2])]
        tracks = []
        # Track 70 follows 7, then jumps to 8 at frame 15; 8's own track 80 ends at 15.
        tracks.append((70, (p[0] if k < 15 else p[1]) + rng.normal(0.0, 0.2, 2)))
        if k < 15:
            tracks.append((80, p[1] + rng.normal(0.0, 0.2, 2)))
        if k >= 18:
            tracks.append((71, p[0] + rng.normal(0.0, 0.2, 2)))
        tracks.append((90, p[2] + rng.normal(0.0, 0.6, 2)))
        frames.append((truth, tracks))
    return frames


def false_tracks(rng):
    paths = walk(rng, 3, 40)
    frames = []
    for k, p in enumerate(paths):
        truth = [(i + 1, p[i]) for i in range(3)]
        tracks = [(i + 1, p[i] + rng.normal(0.0, 0.25, 2)) for i in range(3)]
        # A duplicate of target 1 close by, a far false track, and clutter tracks of a frame.
        if k % 3 != 0:
            tracks.append((40, p[0] + rng.normal(0.0, 0.5, 2)))
        tracks.append((41, np.array([30.0, 30.0]) + rng.normal(0.0, 1.0, 2)))
        for j in range(int(rng.integers(0, 3))):
            tracks.append((1000 + 10 * k + j, rng.uniform(-12.0, 12.0, 2)))
        frames.append((truth, tracks))
    return frames


def empty_frames(rng):
    paths = walk(rng, 2, 30)
    frames = []
    for k, p in enumerate(paths):
        truth = [(1, p[0]), (2, p[1])]
        tracks = [(5, p[0] + rng.normal(0.0, 0.2, 2)), (6, p[1] + rng.normal(0.0, 0.2, 2))]
        if k in (0, 1, 14):
            tracks = []  # no tracks
        if k in (5, 6, 20):
            truth = []  # no truth (the tracks are false)
        if k in (9, 25, 26):
            truth, tracks = [], []  # neither
        if 16 <= k < 20:
            truth = [t for t in truth if t[0] != 2]  # truth 2 leaves and returns
            tracks = [t for t in tracks if t[0] != 6]
        frames.append((truth, tracks))
    return frames


def crowd(rng, frames_n=120, n=10):
    paths = walk(rng, n, frames_n, start_scale=8.0, step=0.2)
    ids = {i: 200 + i for i in range(n)}
    next_id = 300
    frames = []
    for k, p in enumerate(paths):
        present = [i for i in range(n) if not (k > 30 + 5 * i and k < 40 + 5 * i and i % 3 == 0)]
        truth = [(i + 1, p[i]) for i in present]
        if rng.random() < 0.08:  # a swap between two tracks
            a, b = rng.choice(n, 2, replace=False)
            ids[a], ids[b] = ids[b], ids[a]
        if rng.random() < 0.05:  # a track restarts under a new id
            ids[int(rng.integers(n))] = next_id
            next_id += 1
        tracks = []
        for i in present:
            if rng.random() < 0.15:
                continue  # missed
            tracks.append((ids[i], p[i] + rng.normal(0.0, 0.35, 2)))
        for j in range(int(rng.poisson(0.7))):
            tracks.append((5000 + 10 * k + j, rng.uniform(-10.0, 10.0, 2)))
        frames.append((truth, tracks))
    return frames


def to_boxes(rng, frames, scale=20.0, size=(40.0, 90.0), jitter=4.0):
    """Points (metres) to boxes (pixels): a person box around each point, tracks jittered."""
    out = []
    for truth, tracks in frames:
        tb = []
        for i, p in truth:
            w, h = size[0] * (1.0 + 0.1 * np.sin(i)), size[1] * (1.0 + 0.1 * np.cos(i))
            tb.append((i, np.array([scale * p[0] + 400.0 - w / 2, scale * p[1] + 300.0 - h / 2, w, h])))
        hb = []
        for i, p in tracks:
            w = size[0] * (1.0 + rng.normal(0.0, 0.08))
            h = size[1] * (1.0 + rng.normal(0.0, 0.08))
            hb.append(
                (i, np.array([scale * p[0] + 400.0 - w / 2 + rng.normal(0.0, jitter),
                              scale * p[1] + 300.0 - h / 2 + rng.normal(0.0, jitter), w, h]))
            )
        out.append((tb, hb))
    return out


def sequences():
    rng = np.random.default_rng(20261222)
    pts = [
        ("crossing", crossing(rng)),
        ("gaps", gaps(rng)),
        ("transfer", transfer(rng)),
        ("false-tracks", false_tracks(rng)),
        ("empty-frames", empty_frames(rng)),
        ("crowd", crowd(rng)),
    ]
    for name, frames in pts:
        yield name, "points", frames
    yield "boxes-crossing", "boxes", to_boxes(rng, crossing(rng), jitter=2.0)
    yield "boxes-crowd", "boxes", to_boxes(rng, crowd(rng, frames_n=100, n=8), scale=30.0)
    yield "boxes-gaps", "boxes", to_boxes(rng, gaps(rng), scale=25.0, jitter=6.0)


# ---------------------------------------------------------------- peers


def array(objs, width):
    return np.array([o for _, o in objs], dtype=float).reshape(len(objs), width)


def similarity(kind, truth, tracks):
    if kind == "points":
        return _BaseDataset._calculate_euclidean_similarity(array(truth, 2), array(tracks, 2), ZERO_DISTANCE)
    return _BaseDataset._calculate_box_ious(array(truth, 4), array(tracks, 4), box_format="xywh")


def motmetrics_distances(kind, truth, tracks):
    if len(truth) == 0 or len(tracks) == 0:
        return np.empty((len(truth), len(tracks)))
    if kind == "points":
        tau = ZERO_DISTANCE * (1.0 - THRESHOLD)
        return np.sqrt(mm.distances.norm2squared_matrix(array(truth, 2), array(tracks, 2), max_d2=tau * tau))
    return mm.distances.iou_matrix(array(truth, 4), array(tracks, 4), max_iou=1.0 - THRESHOLD)


def plain(v):
    if isinstance(v, np.ndarray):
        return [plain(x) for x in v.tolist()]
    if isinstance(v, (np.floating, float)):
        return float(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    if isinstance(v, list):
        return [plain(x) for x in v]
    return v


def trackeval_input(kind, frames):
    gt_all = sorted({i for truth, _ in frames for i, _ in truth})
    tr_all = sorted({i for _, tracks in frames for i, _ in tracks})
    gmap = {i: k for k, i in enumerate(gt_all)}
    tmap = {i: k for k, i in enumerate(tr_all)}
    data = {
        "gt_ids": [np.array([gmap[i] for i, _ in truth], dtype=int) for truth, _ in frames],
        "tracker_ids": [np.array([tmap[i] for i, _ in tracks], dtype=int) for _, tracks in frames],
        "similarity_scores": [similarity(kind, truth, tracks) for truth, tracks in frames],
        "num_gt_ids": len(gt_all),
        "num_tracker_ids": len(tr_all),
        "num_gt_dets": sum(len(t) for t, _ in frames),
        "num_tracker_dets": sum(len(h) for _, h in frames),
        "num_timesteps": len(frames),
        "seq": "fixture",
    }
    return data


def trackeval_scores(kind, frames):
    data = trackeval_input(kind, frames)
    config = {"THRESHOLD": THRESHOLD, "PRINT_CONFIG": False}
    clear = trackeval.metrics.CLEAR(config).eval_sequence(data)
    identity = trackeval.metrics.Identity(config).eval_sequence(data)
    hota = trackeval.metrics.HOTA().eval_sequence(data)
    return {
        "clear": {k: plain(v) for k, v in clear.items()},
        "identity": {k: plain(v) for k, v in identity.items()},
        "hota": {k: plain(v) for k, v in hota.items()},
    }


MOTMETRICS = [
    "num_frames", "num_objects", "num_predictions", "num_unique_objects", "num_matches",
    "num_switches", "num_false_positives", "num_misses", "num_detections",
    "num_fragmentations", "mostly_tracked", "partially_tracked", "mostly_lost", "mota", "motp",
    "precision", "recall", "idtp", "idfp", "idfn", "idp", "idr", "idf1",
]


def motmetrics_scores(kind, frames):
    acc = mm.MOTAccumulator(auto_id=False)
    for k, (truth, tracks) in enumerate(frames):
        acc.update([i for i, _ in truth], [i for i, _ in tracks], motmetrics_distances(kind, truth, tracks),
                   frameid=k)
    summary = mm.metrics.create().compute(acc, metrics=MOTMETRICS, name="fixture")
    return {m: plain(summary[m].iloc[0]) for m in MOTMETRICS}


def timing():
    """The peers' time for the size of gmphd's criterion benchmark `mot_1000_frames_20_targets`:
    1000 frames of 20 point targets, a tenth missed, 0.3 m noise, four ids exchanged half way
    (best of 3, seconds; TrackEval's eval_sequence on a prepared input, py-motmetrics from the
    accumulator's updates to the computed summary)."""
    import time
    rng = np.random.default_rng(1)
    frames = []
    for k in range(1000):
        truth = [(i, np.array([3.0 * i + 0.01 * k, np.sin(0.02 * k)])) for i in range(20)]
        tracks = [((3 - i if k > 500 and i < 4 else i), p + rng.uniform(-0.3, 0.3, 2))
                  for i, p in truth if rng.random() > 0.1]
        frames.append((truth, tracks))
    best = {}
    def te(metrics):
        data = trackeval_input("points", frames)
        t = time.perf_counter()
        for m in metrics:
            m.eval_sequence(data)
        return time.perf_counter() - t
    config = {"THRESHOLD": THRESHOLD, "PRINT_CONFIG": False}
    best["trackeval_clear_and_identity_s"] = min(
        te([trackeval.metrics.CLEAR(config), trackeval.metrics.Identity(config)]) for _ in range(3))
    best["trackeval_hota_s"] = min(te([trackeval.metrics.HOTA()]) for _ in range(3))
    def mm_run():
        t = time.perf_counter()
        motmetrics_scores("points", frames)
        return time.perf_counter() - t
    best["motmetrics_all_s"] = min(mm_run() for _ in range(3))
    json.dump(best, sys.stdout)
    sys.stdout.write("\n")


def main():
    if sys.argv[1:] == ["--timing"]:
        timing()
        return
    out = {
        "about": "generated by xtask/peers/mot_metrics.py; do not edit",
        "peers": {"motmetrics": mm.__version__, "trackeval": "1.3.0", "numpy": np.__version__},
        "threshold": THRESHOLD,
        "zero_distance": ZERO_DISTANCE,
        "sequences": [],
    }
    for name, kind, frames in sequences():
        out["sequences"].append({
            "name": name,
            "kind": kind,
            "frames": [
                {"truth": [[int(i)] + plain(o) for i, o in truth],
                 "tracks": [[int(i)] + plain(o) for i, o in tracks]}
                for truth, tracks in frames
            ],
            "trackeval": trackeval_scores(kind, frames),
            "motmetrics": motmetrics_scores(kind, frames),
        })
    json.dump(out, sys.stdout, indent=None, separators=(",", ":"))
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()

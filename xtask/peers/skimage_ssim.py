"""scikit-image's SSIM and PSNR against `imss quality --metrics` on random smooth images,
and scikit-image's SSIM time on a 512 x 512 image. Optional: the project never depends on
Python; run it from a venv with numpy, scipy and scikit-image after `cargo build --release -p xtask`.

    python xtask/peers/skimage_ssim.py target/release/xtask
"""
import json
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.ndimage import gaussian_filter
from skimage.io import imsave
from skimage.metrics import peak_signal_noise_ratio, structural_similarity

xtask = sys.argv[1]
rng = np.random.default_rng(3)
worst = {"ssim_skimage": 0.0, "ssim_wang2004": 0.0, "psnr": 0.0}
with tempfile.TemporaryDirectory() as tmp:
    for n in [64, 100, 257, 512]:
        x = np.clip(gaussian_filter(rng.random((n, n)) * 255, 2) * 2 - 128, 0, 255).astype(np.uint8)
        y = np.clip(x + rng.normal(0, 12, x.shape), 0, 255).astype(np.uint8)
        imsave(f"{tmp}/x.png", x, check_contrast=False)
        imsave(f"{tmp}/y.png", y, check_contrast=False)
        ours = json.loads(subprocess.check_output([xtask, "quality", "--metrics", f"{tmp}/x.png", f"{tmp}/y.png"]))
        xf, yf = x.astype(float), y.astype(float)
        ref = {
            "ssim_skimage": structural_similarity(xf, yf, data_range=255),
            "ssim_wang2004": structural_similarity(xf, yf, data_range=255, gaussian_weights=True, sigma=1.5, use_sample_covariance=False),
            "psnr": peak_signal_noise_ratio(xf, yf, data_range=255),
        }
        for k in worst:
            worst[k] = max(worst[k], abs(ours[k] - ref[k]))
print("max |ours - scikit-image|:", json.dumps(worst))
x = rng.random((512, 512)) * 255
y = np.clip(x + rng.normal(0, 10, x.shape), 0, 255)
for name, kw in [("default (uniform 7)", {}), ("gaussian 11, sigma 1.5", dict(gaussian_weights=True, sigma=1.5, use_sample_covariance=False))]:
    ts = []
    for _ in range(20):
        t = time.perf_counter()
        structural_similarity(x, y, data_range=255, **kw)
        ts.append(time.perf_counter() - t)
    print(f"scikit-image SSIM 512x512 {name}: median {np.median(ts) * 1e3:.2f} ms")

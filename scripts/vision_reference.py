"""OpenCV / scikit-image / scikit-learn reference outputs and timings for `hri vision eval t3` and
`hri vision bench` (VISION.md). Run through scripts/vision-reference, which makes the venv.

Usage: vision_reference.py SHARED_DIR OUT_DIR
Writes OUT_DIR/opencv.json and, per image pair, the grey images OpenCV decoded (OUT_DIR/<pair>_{a,b}.png), so
that both sides track on identical pixels.
"""

import json
import sys
import time
from pathlib import Path

import cv2
import numpy as np


def best_of(fn, repeats=7):
    best = float("inf")
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best


def main():
    shared, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    cv2.setNumThreads(1)
    samples = shared / "vision-data" / "opencv-samples"
    pairs = {
        "basketball": (samples / "basketball1.png", samples / "basketball2.png"),
        "rubberwhale": (samples / "rubberwhale1.png", samples / "rubberwhale2.png"),
        "vtest": (samples / "vtest_frames" / "frame_0000.jpg", samples / "vtest_frames" / "frame_0001.jpg"),
    }
    report = {"opencv_version": cv2.__version__, "pairs": {}}
    for name, (a, b) in pairs.items():
        ga = cv2.cvtColor(cv2.imread(str(a)), cv2.COLOR_BGR2GRAY)
        gb = cv2.cvtColor(cv2.imread(str(b)), cv2.COLOR_BGR2GRAY)
        cv2.imwrite(str(out / f"{name}_a.png"), ga)
        cv2.imwrite(str(out / f"{name}_b.png"), gb)
        pts, t_gftt = best_of(lambda: cv2.goodFeaturesToTrack(ga, 300, 0.01, 5))
        pts = pts.astype(np.float32)
        lk = lambda: cv2.calcOpticalFlowPyrLK(
            ga, gb, pts, None, winSize=(21, 21), maxLevel=3,
            criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.01))
        (nxt, status, _err), t_lk = best_of(lk)
        report["pairs"][name] = {
            "a": f"{name}_a.png",
            "b": f"{name}_b.png",
            "width": int(ga.shape[1]),
            "height": int(ga.shape[0]),
            "corners": pts.reshape(-1, 2).tolist(),
            "next": nxt.reshape(-1, 2).tolist(),
            "status": status.reshape(-1).astype(int).tolist(),
            "seconds_good_features": t_gftt,
            "seconds_lk": t_lk,
        }
    (out / "opencv.json").write_text(json.dumps(report))
    print(f"wrote {out / 'opencv.json'} (OpenCV {cv2.__version__})")


if __name__ == "__main__":
    main()

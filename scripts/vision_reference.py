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
    # ORB (cv2.ORB_create(500), defaults) on graf1, graf3 and each pair's first image: keypoints (level-0
    # coordinates, octave, size, angle, response), descriptors (hex) and best-of-15 seconds of detectAndCompute.
    orb = cv2.ORB_create(500)
    report["orb"] = {}
    stills = {"graf1": samples / "graf1.png", "graf3": samples / "graf3.png"}
    stills.update({name: out / f"{name}_a.png" for name in pairs})
    for name, path in stills.items():
        g = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE) if path.parent == out else \
            cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2GRAY)
        cv2.imwrite(str(out / f"{name}_orb.png"), g)
        (kps, des), t = best_of(lambda: orb.detectAndCompute(g, None), 15)
        report["orb"][name] = {
            "image": f"{name}_orb.png",
            "keypoints": [[k.pt[0], k.pt[1], k.octave, k.size, k.angle, k.response] for k in kps],
            "descriptors": [bytes(d).hex() for d in des],
            "seconds": t,
        }
    # graf1 -> graf3 through H1to3p.xml: OpenCV's cross-checked Hamming matches and their precision at 3 px.
    fs = cv2.FileStorage(str(samples / "H1to3p.xml"), cv2.FILE_STORAGE_READ)
    h = fs.getNode("H13").mat()
    fs.release()
    k1, d1 = orb.detectAndCompute(cv2.imread(str(out / "graf1_orb.png"), cv2.IMREAD_GRAYSCALE), None)
    k3, d3 = orb.detectAndCompute(cv2.imread(str(out / "graf3_orb.png"), cv2.IMREAD_GRAYSCALE), None)
    matches = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True).match(d1, d3)
    p1 = np.array([k1[m.queryIdx].pt for m in matches], dtype=np.float64)
    p3 = np.array([k3[m.trainIdx].pt for m in matches], dtype=np.float64)
    mapped = cv2.perspectiveTransform(p1.reshape(-1, 1, 2), h).reshape(-1, 2)
    right = np.linalg.norm(mapped - p3, axis=1) <= 3.0
    report["graf"] = {"first": "graf1", "second": "graf3", "homography": h.tolist(), "matches": len(matches),
                      "precision_3px": float(right.mean()) if len(matches) else 0.0}
    # scikit-image's Felzenszwalb on colour stills (decoded once, written as PNG for both sides).
    from skimage.segmentation import felzenszwalb
    report["felzenszwalb"] = {}
    for name in ["smarties.png", "fruits.jpg", "baboon.jpg"]:
        rgb = cv2.cvtColor(cv2.imread(str(samples / name)), cv2.COLOR_BGR2RGB)
        stem = name.split(".")[0]
        cv2.imwrite(str(out / f"{stem}_rgb.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        for scale, sigma, min_size in [(100, 0.8, 50), (300, 0.8, 100)]:
            labels, t = best_of(lambda: felzenszwalb(rgb, scale=scale, sigma=sigma, min_size=min_size), 3)
            key = f"{stem}_s{scale}_m{min_size}"
            cv2.imwrite(str(out / f"{key}_labels.png"), labels.astype(np.uint16))
            report["felzenszwalb"][key] = {
                "image": f"{stem}_rgb.png", "labels": f"{key}_labels.png", "scale": scale, "sigma": sigma,
                "min_size": min_size, "segments": int(labels.max()) + 1, "seconds": t,
            }
    # scikit-learn's GaussianMixture (k = 3, full covariances) on fruits' pixels: even ones fit, odd ones scored.
    from sklearn.mixture import GaussianMixture
    rgb = cv2.cvtColor(cv2.imread(str(out / "fruits_rgb.png")), cv2.COLOR_BGR2RGB).reshape(-1, 3)[:34000] / 255.0
    train, test = rgb[0::2], rgb[1::2]
    gm, t = best_of(lambda: GaussianMixture(3, covariance_type="full", reg_covar=1e-6, random_state=0).fit(train), 3)
    report["gmm"] = {"image": "fruits_rgb.png", "pixels": 34000, "k": 3, "train_pixels": len(train),
                     "test_mean_log_likelihood": float(gm.score(test)), "seconds": t}
    # Look-up labelling: a 7-bit pixel -> label table (nearest of 8 colours at each cell's centre) applied
    # to a 640x480 frame by numpy indexing, the idiom a Python user would write; the table goes to our side
    # as raw bytes, so both label with the very same table.
    frame = cv2.resize(cv2.imread(str(samples / "vtest_frames" / "frame_0000.jpg")), (640, 480),
                       interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(out / "lut_frame.png"), frame)
    rgb = cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
    bits, shift = 7, 1
    levels = np.arange(1 << bits) * (1 << shift) + (1 << shift) // 2
    r, g, b = np.meshgrid(levels, levels, levels, indexing="ij")
    cells = np.stack([r, g, b], -1).reshape(-1, 3).astype(np.float32)
    colours = np.array([[20, 20, 20], [230, 230, 230], [200, 40, 40], [40, 180, 60], [50, 60, 190],
                        [210, 200, 60], [120, 80, 50], [130, 130, 140]], np.float32)
    # Nearest colour, one colour at a time (a cells x colours x 3 array would take 200 MB); ties keep the
    # first colour, as argmin does.
    table = np.zeros(len(cells), np.uint8)
    best = np.full(len(cells), np.inf, np.float32)
    for k, c in enumerate(colours):
        d = ((cells - c) ** 2).sum(-1)
        closer = d < best
        table[closer], best[closer] = k, d[closer]
    (out / "lut_table.bin").write_bytes(table.tobytes())
    r8, g8, b8 = (rgb[..., c].astype(np.intp) >> shift for c in range(3))

    def label():
        return table[(r8 << (2 * bits)) | (g8 << bits) | b8]

    labels, t = best_of(label)
    cv2.imwrite(str(out / "lut_labels.png"), labels)
    report["lut"] = {"image": "lut_frame.png", "table": "lut_table.bin", "labels": "lut_labels.png", "bits": bits,
                     "seconds": t}
    (out / "opencv.json").write_text(json.dumps(report))
    print(f"wrote {out / 'opencv.json'} (OpenCV {cv2.__version__})")


if __name__ == "__main__":
    main()

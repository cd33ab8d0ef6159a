#!/usr/bin/env python3
"""How well can any allocation driven by a saliency map do, given how the noise really falls?

Two uniform renders A and B of the same frame at N spp with different seeds give each pixel's
per-sample variance (N (A - B)^2 / 2 of display luma, 3x3 mean) and the reference's own error
(weighted MSE of A against the reference minus half that of A against B). With per-pixel MSE
v_i / n_i, the weighted MSE ratio of an allocation n against uniform at the same mean M is
sqrt(sum w v / n / (sum w v / M)). Printed for: the square-root curve, the best power of the
map, the best of any function of the map (quantile bins; per bin n ~ sqrt(mean w v), Lagrange),
and an oracle that knows every pixel's variance; all with counts clamped to [1, 64].

  selective render scenes/test_room.json --frame 24 --width 900 --height 900 --spp 8 --seed 0 --out a
  selective render scenes/test_room.json --frame 24 --width 900 --height 900 --spp 8 --seed 7 --out b
  selective saliency --image REFERENCE.exr --out refmap          # the weights
  selective saliency scenes/test_room.json --frame 24 --width 900 --height 900 --out selmap
  python3 tests/bench/map_bound.py a.exr b.exr REFERENCE.exr refmap/X.saliency.exr \\
      selmap/test_room.0024.saliency.exr --spp 8

Needs numpy and OpenCV (python3-numpy, python3-opencv; .ci/install-deps.sh installs both).
"""
import argparse
import os

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
import cv2  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    im = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if im is None:
        raise SystemExit(f"map_bound: cannot read {path}")
    im = im.astype(np.float64)
    return im[..., ::-1] if im.ndim == 3 else im


def display_luma(linear):
    v = np.clip(linear, 0.0, 1.0)
    e = np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    return 0.2126 * e[..., 0] + 0.7152 * e[..., 1] + 0.0722 * e[..., 2]


def grey(path):
    im = read(path)
    return im[..., 0] if im.ndim == 3 else im


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("a"), p.add_argument("b"), p.add_argument("reference")
    p.add_argument("weights"), p.add_argument("map")
    p.add_argument("--spp", type=float, default=8.0, help="the spp of A and B")
    p.add_argument("--max-spp", type=float, default=64.0)
    args = p.parse_args()
    A, B = display_luma(read(args.a)), display_luma(read(args.b))
    R = display_luma(read(args.reference))
    w, m = grey(args.weights).ravel(), grey(args.map).ravel()
    v = cv2.blur((A - B) ** 2 / 2 * args.spp, (3, 3)).ravel()
    floor = np.sum(w * (A - R).ravel() ** 2) / np.sum(w) - np.sum(w * (A - B).ravel() ** 2) / (2 * np.sum(w))
    print(f"weighted RMSE: A against the reference {np.sqrt(np.sum(w * (A - R).ravel() ** 2) / np.sum(w)):.4f}, "
          f"the reference's own error {np.sqrt(max(floor, 0)):.4f}")

    def alloc(score, M):
        lo, hi = 0.0, 1e9
        for _ in range(200):
            k = 0.5 * (lo + hi)
            if np.mean(np.clip(k * score, 1, args.max_spp)) > M:
                hi = k
            else:
                lo = k
        return np.clip(0.5 * (lo + hi) * score, 1, args.max_spp)

    def ratio(n, M):
        return np.sqrt(np.sum(w * v / n) / (np.sum(w * v) / M))

    for M in (4.0, 8.0):
        edges = np.quantile(m, np.linspace(0, 1, 257))
        idx = np.clip(np.searchsorted(edges, m, side="right") - 1, 0, 255)
        per_bin = np.bincount(idx, weights=w * v, minlength=256)
        count = np.maximum(np.bincount(idx, minlength=256), 1)
        power, best_power = min((ratio(alloc(m ** q, M), M), q) for q in np.linspace(0.1, 2, 39))
        print(f"mean {M:g} spp: sqrt curve {ratio(alloc(np.sqrt(m), M), M):.3f}, "
              f"best power {power:.3f} (exponent {best_power:.2f}), "
              f"best function of the map {ratio(alloc(np.sqrt(per_bin / count)[idx], M), M):.3f}, "
              f"oracle {ratio(alloc(np.sqrt(w * v), M), M):.3f}, "
              f"flat-variance bound {np.sqrt(np.mean(np.sqrt(w)) ** 2 / np.mean(w)):.3f}")


if __name__ == "__main__":
    main()

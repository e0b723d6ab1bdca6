#!/usr/bin/env python3
"""Evaluate `stairpilot depth` output against a simulated sequence's ground truth (docs/depth.md).

    .venv/bin/python scripts/eval/eval_depth.py --sequence /tmp/seq --depth /tmp/out [--json r.json]

Metrics (all over pixels whose true depth is in [--min-z, --max-z], default 0.3-4 m):
  abs_rel    |z_est - z_true| / z_true over pixels that have an estimate: median, mean, share < 5 %/10 %
  density    share of *textured* pixels that have an estimate. Textured: the 7x7 mean of the image's
             gradient magnitude (central differences / 2, grey levels per pixel, the unit of
             the filter's min_grad) is at least --texture-grad (default 4); floor, treads, walls with
             texture qualify, plain paint does not.
  coverage   share of all pixels with an estimate.
  treads     per tread and frame where the tread's mean true depth is within --tread-band of
             --tread-distance (1.5 +- 0.25 m): plane fit (SVD) of the estimated 3-D points of its
             pixels (label 1, eroded by --tread-erode px so boundary pixels are not counted);
             RMS orthogonal residual and the plane's tilt from horizontal. Treads are told apart
             by their true height (world z / rise) from the true depth and the sequence's poses.
Frames before the first one with any estimate are the filter's warm-up; metrics are given for
frames from there on ("steady") and for all frames.

--figure PNG draws one frame (--figure-frame INDEX, default: the frame with the highest
coverage): the image with the step edges found in the *estimated* depth, the
estimated depth, the true depth and the relative error. A step edge here is where, going down an
image column, the estimated surface turns from a tread (normal within 30 deg of vertical, in the
world frame of the frame's pose) to a riser (normal within 30 deg of horizontal) or back; the true
tread/riser boundaries from the labels are drawn beside them for comparison.
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np
from PIL import Image


def load_png(path):
    return np.array(Image.open(path))


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def quat_to_R(qx, qy, qz, qw):
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    qx, qy, qz, qw = qx / n, qy / n, qz / n, qw / n
    return np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
    ])


def undistort_grid(intr):
    """Normalised undistorted (x, y) for every pixel centre, by fixed-point iteration."""
    w, h = intr["width"], intr["height"]
    k1, k2, p1, p2, k3 = (list(intr.get("distortion", [0, 0, 0, 0, 0])) + [0] * 5)[:5]
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    xd = (u - intr["cx"]) / intr["fx"]
    yd = (v - intr["cy"]) / intr["fy"]
    x, y = xd.copy(), yd.copy()
    for _ in range(40):
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        x = (xd - dx) / radial
        y = (yd - dy) / radial
    return x, y


def box_mean(a, r):
    """Mean over a (2r+1)^2 window (edge-padded), by integral images."""
    p = np.pad(a, r + 1, mode="edge").astype(np.float64)
    c = p.cumsum(0).cumsum(1)
    k = 2 * r + 1
    s = c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]
    return s[: a.shape[0], : a.shape[1]] / (k * k)


def gradient_magnitude(gray):
    g = gray.astype(np.float64)
    gx = np.zeros_like(g)
    gy = np.zeros_like(g)
    gx[:, 1:-1] = 0.5 * (g[:, 2:] - g[:, :-2])
    gy[1:-1, :] = 0.5 * (g[2:, :] - g[:-2, :])
    return np.hypot(gx, gy)


def erode(mask, r):
    if r <= 0:
        return mask
    m = mask.copy()
    for _ in range(r):
        n = m.copy()
        n[1:, :] &= m[:-1, :]
        n[:-1, :] &= m[1:, :]
        n[:, 1:] &= m[:, :-1]
        n[:, :-1] &= m[:, 1:]
        n[0, :] = n[-1, :] = n[:, 0] = n[:, -1] = False
        m = n
    return m


def plane_fit(P):
    c = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - c, full_matrices=False)
    n = vt[2]
    res = (P - c) @ n
    return n, float(np.sqrt(np.mean(res * res)))


def evaluate(args):
    seq = args.sequence
    intr = json.load(open(os.path.join(seq, "intrinsics.json")))
    frames = read_csv(os.path.join(seq, "frames.csv"))
    out_rows = read_csv(os.path.join(args.depth, "frames.csv"))
    stairs = json.load(open(os.path.join(seq, "stairs.json"))).get("stairs", []) if os.path.exists(
        os.path.join(seq, "stairs.json")) else []
    rise = stairs[0]["rise"] if stairs else None
    xn, yn = undistort_grid(intr)

    rel_all, rel_steady = [], []
    dens_num = dens_den = dens_num_s = dens_den_s = 0
    cov_all, cov_steady = [], []
    per_frame = []
    treads = []
    steady = False
    step = max(1, args.every)
    for k, row in enumerate(out_rows):
        if k % step:
            continue
        i = int(row["index"])
        fr = frames[i]
        est = load_png(os.path.join(args.depth, row["depth"])).astype(np.float64) / 1000.0
        if not steady and np.any(est > 0):
            steady = True
        gt_path = os.path.join(seq, fr["depth"]) if fr.get("depth") else ""
        if not gt_path or not os.path.exists(gt_path):
            continue
        gt = load_png(gt_path).astype(np.float64) / 1000.0
        gray = np.array(Image.open(os.path.join(seq, fr["image"])).convert("L"))
        valid = (gt >= args.min_z) & (gt <= args.max_z)
        textured = box_mean(gradient_magnitude(gray), 3) >= args.texture_grad
        have = est > 0
        m = valid & have
        rel = np.abs(est[m] - gt[m]) / gt[m]
        rel_all.append(rel)
        tv = valid & textured
        dens_num += int(np.count_nonzero(tv & have))
        dens_den += int(np.count_nonzero(tv))
        cov_all.append(float(np.mean(have)))
        if steady:
            rel_steady.append(rel)
            dens_num_s += int(np.count_nonzero(tv & have))
            dens_den_s += int(np.count_nonzero(tv))
            cov_steady.append(float(np.mean(have)))
        per_frame.append({
            "index": i, "status": row["status"],
            "median_abs_rel": float(np.median(rel)) if rel.size else None,
            "density": float(np.count_nonzero(tv & have) / max(1, np.count_nonzero(tv))),
            "coverage": float(np.mean(have)),
        })

        # Treads as planes.
        if rise and fr.get("labels"):
            lab = load_png(os.path.join(seq, fr["labels"]))
            R = quat_to_R(float(fr["qx"]), float(fr["qy"]), float(fr["qz"]), float(fr["qw"]))
            p = np.array([float(fr["x"]), float(fr["y"]), float(fr["z"])])
            tread = erode(lab == 1, args.tread_erode) & (gt > 0)
            if np.count_nonzero(tread) == 0:
                continue
            # World height of each tread pixel from the true depth -> tread number.
            zc = gt[tread]
            pc = np.stack([xn[tread] * zc, yn[tread] * zc, zc], axis=1)
            zw = pc @ R.T[:, 2] + p[2]
            num = np.rint(zw / rise).astype(int)
            est_t = est[tread]
            xs, ys = xn[tread], yn[tread]
            for n in np.unique(num):
                sel = num == n
                if np.count_nonzero(sel) < args.tread_min_pixels:
                    continue
                dist = float(np.mean(zc[sel]))
                if abs(dist - args.tread_distance) > args.tread_band:
                    continue
                e = est_t[sel]
                ok = e > 0
                if np.count_nonzero(ok) < args.tread_min_pixels:
                    treads.append({"index": i, "tread": int(n), "distance": dist, "pixels": int(np.count_nonzero(sel)),
                                   "estimated": int(np.count_nonzero(ok)), "rms_m": None, "tilt_deg": None})
                    continue
                P = np.stack([xs[sel][ok] * e[ok], ys[sel][ok] * e[ok], e[ok]], axis=1)
                nrm, rms = plane_fit(P)
                nw = R @ nrm
                tilt = math.degrees(math.acos(min(1.0, abs(nw[2]))))
                Pt = np.stack([xs[sel][ok] * zc[sel][ok], ys[sel][ok] * zc[sel][ok], zc[sel][ok]], axis=1)
                _, rms_true = plane_fit(Pt)
                treads.append({"index": i, "tread": int(n), "distance": dist, "pixels": int(np.count_nonzero(sel)),
                               "estimated": int(np.count_nonzero(ok)), "rms_m": rms, "rms_true_m": rms_true,
                               "tilt_deg": tilt})

    def stats(rels):
        if not rels:
            return None
        r = np.concatenate(rels) if rels else np.array([])
        if r.size == 0:
            return {"pixels": 0}
        return {"pixels": int(r.size), "median": float(np.median(r)), "mean": float(np.mean(r)),
                "within_5pct": float(np.mean(r < 0.05)), "within_10pct": float(np.mean(r < 0.10)),
                "p90": float(np.percentile(r, 90))}

    fitted = [t for t in treads if t["rms_m"] is not None]
    rms = np.array([t["rms_m"] for t in fitted]) if fitted else np.array([])
    summary = {
        "sequence": seq, "depth": args.depth, "frames_evaluated": len(per_frame),
        "range_m": [args.min_z, args.max_z], "texture_grad": args.texture_grad,
        "abs_rel_steady": stats(rel_steady), "abs_rel_all": stats(rel_all),
        "density_textured_steady": dens_num_s / max(1, dens_den_s),
        "density_textured_all": dens_num / max(1, dens_den),
        "coverage_steady": float(np.mean(cov_steady)) if cov_steady else 0.0,
        "coverage_all": float(np.mean(cov_all)) if cov_all else 0.0,
        "treads": {
            "distance_m": [args.tread_distance - args.tread_band, args.tread_distance + args.tread_band],
            "samples": len(treads), "fitted": len(fitted),
            "rms_median_m": float(np.median(rms)) if rms.size else None,
            "rms_p90_m": float(np.percentile(rms, 90)) if rms.size else None,
            "share_rms_le_1p5cm": float(np.mean(rms <= 0.015)) if rms.size else None,
            "tilt_median_deg": float(np.median([t["tilt_deg"] for t in fitted])) if fitted else None,
            "estimated_share_median": float(np.median([t["estimated"] / t["pixels"] for t in treads])) if treads else None,
        },
    }
    return summary, per_frame, treads


def surface_classes(est, xn, yn, R, smooth=2):
    """Per pixel: 1 tread-like (world normal near vertical), 2 riser-like (near horizontal), 0 unknown."""
    z = est.copy()
    have = z > 0
    P = np.stack([xn * z, yn * z, z], axis=2)
    # Differences over 2*smooth+1 px in u and v of the camera-frame points.
    k = smooth
    du = np.zeros_like(P)
    dv = np.zeros_like(P)
    du[:, k:-k] = P[:, 2 * k:] - P[:, :-2 * k]
    dv[k:-k, :] = P[2 * k:, :] - P[:-2 * k, :]
    ok = np.zeros_like(have)
    ok[k:-k, k:-k] = (have[k:-k, 2 * k:] & have[k:-k, :-2 * k] & have[2 * k:, k:-k] & have[:-2 * k, k:-k]
                      & have[k:-k, k:-k])
    n = np.cross(du, dv)
    norm = np.linalg.norm(n, axis=2)
    ok &= norm > 0
    nz_world = np.abs((n @ R.T)[:, :, 2]) / np.maximum(norm, 1e-12)
    cls = np.zeros(est.shape, dtype=np.uint8)
    cls[ok & (nz_world > math.cos(math.radians(30)))] = 1
    cls[ok & (nz_world < math.sin(math.radians(30)))] = 2
    return cls


def column_transitions(cls, min_run=3):
    """(v, u) where a column's class changes between 1 and 2, each side at least min_run px long."""
    pts = []
    h, w = cls.shape
    for u in range(0, w, 2):
        col = cls[:, u]
        last, run, start = 0, 0, 0
        runs = []
        for v in range(h):
            c = col[v]
            if c == last:
                run += 1
                continue
            if last in (1, 2) and run >= min_run:
                runs.append((last, start, v - 1))
            last, run, start = c, 1, v
        if last in (1, 2) and run >= min_run:
            runs.append((last, start, h - 1))
        for (c0, _, e0), (c1, s1, _) in zip(runs, runs[1:]):
            if c0 != c1 and s1 - e0 <= 6:
                pts.append(((e0 + s1) / 2.0, u))
    return pts


def draw_figure(args, seq, intr, frames, out_rows, per_frame):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if args.figure_frame is not None:
        index = args.figure_frame
    else:
        best, index = -1, None
        for pf in per_frame:
            if pf["median_abs_rel"] is None:
                continue
            if pf["coverage"] > best:
                best, index = pf["coverage"], pf["index"]
    if index is None:
        print("eval_depth: --figure: no frame with an estimate", file=sys.stderr)
        return 2
    row = next((r for r in out_rows if int(r["index"]) == index), None)
    if row is None:
        print(f"eval_depth: --figure-frame {index}: not in {args.depth}/frames.csv", file=sys.stderr)
        return 2
    fr = frames[index]
    est = load_png(os.path.join(args.depth, row["depth"])).astype(np.float64) / 1000.0
    gt = load_png(os.path.join(seq, fr["depth"])).astype(np.float64) / 1000.0
    img = np.array(Image.open(os.path.join(seq, fr["image"])).convert("RGB"))
    xn, yn = undistort_grid(intr)
    R = quat_to_R(float(fr["qx"]), float(fr["qy"]), float(fr["qz"]), float(fr["qw"]))
    edges = column_transitions(surface_classes(est, xn, yn, R))
    true_edges = []
    if fr.get("labels"):
        lab = load_png(os.path.join(seq, fr["labels"]))
        true_edges = column_transitions(np.where(lab == 1, 1, np.where(lab == 2, 2, 0)).astype(np.uint8), 1)
    valid = (gt >= args.min_z) & (gt <= args.max_z) & (est > 0)
    rel = np.full(est.shape, np.nan)
    rel[valid] = np.abs(est[valid] - gt[valid]) / gt[valid]
    vmax = float(np.percentile(gt[gt > 0], 98)) if np.any(gt > 0) else args.max_z

    fig, axes = plt.subplots(2, 2, figsize=(13, 7.6))
    ax = axes[0, 0]
    ax.imshow(img)
    if true_edges:
        tv, tu = zip(*true_edges)
        ax.scatter(tu, tv, s=2, c="lime", marker=".", label="true tread/riser boundary (labels)")
    if edges:
        ev, eu = zip(*edges)
        ax.scatter(eu, ev, s=3, c="red", marker=".", label="step edge from the estimated depth")
    ax.legend(loc="lower left", fontsize=8, markerscale=4)
    ax.set_title(f"frame {index} (t = {float(fr['t']):.2f} s)")
    est_show = np.where(est > 0, est, np.nan)
    for a, data, title in ((axes[0, 1], est_show, "estimated depth [m] (white: no value)"),
                           (axes[1, 0], np.where(gt > 0, gt, np.nan), "true depth [m]")):
        im = a.imshow(data, cmap="viridis", vmin=0.0, vmax=vmax)
        a.set_title(title)
        fig.colorbar(im, ax=a, fraction=0.03)
    im = axes[1, 1].imshow(rel * 100.0, cmap="magma", vmin=0.0, vmax=10.0)
    med = float(np.nanmedian(rel)) * 100.0 if np.any(valid) else float("nan")
    axes[1, 1].set_title(f"|relative error| [%], 0.3-4 m (median {med:.1f} %)")
    fig.colorbar(im, ax=axes[1, 1], fraction=0.03)
    for a in axes.ravel():
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(f"stairpilot depth on {os.path.basename(os.path.normpath(seq))}"
                 f" (method and poses: {args.figure_label})", fontsize=11)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=90)
    print(f"eval_depth: wrote {args.figure} (frame {index}, {len(edges)} step-edge points)", file=sys.stderr)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sequence", required=True)
    ap.add_argument("--depth", required=True, help="output folder of stairpilot depth")
    ap.add_argument("--min-z", type=float, default=0.3)
    ap.add_argument("--max-z", type=float, default=4.0)
    ap.add_argument("--texture-grad", type=float, default=4.0)
    ap.add_argument("--tread-distance", type=float, default=1.5)
    ap.add_argument("--tread-band", type=float, default=0.25)
    ap.add_argument("--tread-erode", type=int, default=2)
    ap.add_argument("--tread-min-pixels", type=int, default=200)
    ap.add_argument("--every", type=int, default=1, help="evaluate every n-th frame")
    ap.add_argument("--json", help="write the summary (and per-frame rows) here")
    ap.add_argument("--figure", help="draw one frame into this PNG (see above)")
    ap.add_argument("--figure-frame", type=int, help="the frame index to draw (default: the best-covered one)")
    ap.add_argument("--figure-label", default="ours, ground-truth poses", help="what the title says was run")
    args = ap.parse_args()
    for p in (os.path.join(args.sequence, "frames.csv"), os.path.join(args.depth, "frames.csv")):
        if not os.path.exists(p):
            print(f"eval_depth: {p} not found", file=sys.stderr)
            return 2
    summary, per_frame, treads = evaluate(args)
    print(json.dumps(summary, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": summary, "frames": per_frame, "treads": treads}, f, indent=1)
    if args.figure:
        intr = json.load(open(os.path.join(args.sequence, "intrinsics.json")))
        frames = read_csv(os.path.join(args.sequence, "frames.csv"))
        out_rows = read_csv(os.path.join(args.depth, "frames.csv"))
        return draw_figure(args, args.sequence, intr, frames, out_rows, per_frame)
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Plot where a `stairpilot vo` run tracked and where it had no pose.

    python3 scripts/eval/plot_vo_frames.py --frames frames.csv --out tracking.png

`frames.csv` is what `stairpilot vo --frames-out` writes (one row per front frame). The plot has
the tracks and pose inliers over time, the time line coloured by tracking state, and the yaw of
the navigation, so that a loss can be placed in the manoeuvre. Prints the frames per state.
Exit code 2 on unreadable input.
"""
import argparse
import csv
import sys

STATE_COLOURS = {
    "tracking": "#2ca02c",
    "weak": "#ff7f0e",
    "lost": "#d62728",
    "initialising": "#7f7f7f",
    "not-started": "#dddddd",
}


def read_frames(path):
    rows = []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        needed = {"t", "state", "tracks", "inliers", "yaw_deg"}
        if reader.fieldnames is None or not needed.issubset(reader.fieldnames):
            raise ValueError(f"{path}: not a `stairpilot vo --frames-out` file (needs columns {sorted(needed)})")
        for line, r in enumerate(reader, start=2):
            try:
                rows.append((float(r["t"]), r["state"], int(r["tracks"]), int(r["inliers"]), float(r["yaw_deg"])))
            except ValueError as e:
                raise ValueError(f"{path}:{line}: {e}") from e
    if not rows:
        raise ValueError(f"{path}: no frames")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", required=True, help="CSV from stairpilot vo --frames-out")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--title", default=None, help="plot title (default: the file name)")
    a = ap.parse_args()
    try:
        rows = read_frames(a.frames)
    except (OSError, ValueError) as e:
        print(f"plot_vo_frames: {e}", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = [r[0] for r in rows]
    fig, (ax, ay) = plt.subplots(2, 1, sharex=True, figsize=(10, 5.5), gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(t, [r[2] for r in rows], lw=1, label="tracks", color="#1f77b4")
    ax.plot(t, [r[3] for r in rows], lw=1, label="pose inliers", color="#9467bd")
    top = max(max(r[2] for r in rows), 1) * 1.1
    # The state as a coloured band along the top.
    counts = {}
    for i, r in enumerate(rows):
        counts[r[1]] = counts.get(r[1], 0) + 1
        t1 = rows[i + 1][0] if i + 1 < len(rows) else r[0]
        ax.axvspan(r[0], t1, ymin=0.94, ymax=1.0, color=STATE_COLOURS.get(r[1], "black"), lw=0)
    for s, c in STATE_COLOURS.items():
        if s in counts:
            ax.plot([], [], color=c, lw=6, label=f"{s} ({counts[s]} frames)")
    ax.set_ylim(0, top)
    ax.set_ylabel("features")
    ax.legend(loc="lower right", fontsize=8, ncol=2)
    ax.set_title(a.title or a.frames)
    # Unwrapped, so that a turn through 180 deg is one curve.
    yaw, prev, off = [], None, 0.0
    for r in rows:
        if prev is not None and r[4] == r[4]:
            d = r[4] - prev
            off -= 360.0 * round(d / 360.0)
        yaw.append(r[4] + off)
        if r[4] == r[4]:
            prev = r[4]
    ay.plot(t, yaw, lw=1, color="black")
    ay.set_ylabel("yaw [deg]")
    ay.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(", ".join(f"{s} {n}" for s, n in sorted(counts.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())

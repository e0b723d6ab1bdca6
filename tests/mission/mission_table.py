#!/usr/bin/env python3
"""Mission success over seeded variants of the stair scenes (issue 10).

Each variant is one `stairpilot serve --sim SCENE --seed N --auto-consent --auto-start
--exit-when-done --headless` run in real time (the simulated drone as a child process): take off,
explore, detect, fly to the top and land. The truth (the staircase's top, the final position, a
crash) comes from the simulator (its report / truth record, through the service's report).

Criteria: at least 9 of the 10 stair variants end within 0.3 m of the true top without a crash;
in the no-stairs scenes, zero "go?" prompts.

  --stairpilot EXE   the stairpilot binary
  --set full|subset  full: 10 stair variants + every no-stairs scene; subset (ctest): 1 + 1
  --out FILE         all reports as JSON
  --check            exit 1 when the criteria are not met (the subset must pass every run)
  --jobs N           runs at the same time (default 1). Each run is real time and uses about a
                     quarter of this 2-core machine, so ctest's subset flies its two at once.
Prints a markdown table. Each run takes 1-4 minutes.
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

# (scene, seed): seeds change sensor noise, Wi-Fi, textures and the detector's inputs.
STAIRS = [
    ("scenarios/stairs-straight.yaml", 1),
    ("scenarios/stairs-straight.yaml", 2),
    ("scenarios/stairs-straight.yaml", 3),
    ("scenarios/scene-straight-wood.yaml", 11),
    ("scenarios/scene-straight-wood.yaml", 12),
    ("scenarios/scene-wide-shallow.yaml", 1),
    ("scenarios/scene-bright.yaml", 1),
    ("scenarios/scene-dark.yaml", 1),
    ("scenarios/scene-clutter.yaml", 1),
    ("scenarios/scene-off-axis-35.yaml", 1),
]
NO_STAIRS = [
    ("scenarios/scene-no-stairs-tiles.yaml", 23),
    ("scenarios/scene-no-stairs-shelves.yaml", 1),
]


def run_one(exe, scene, seed, timeout_s):
    with tempfile.TemporaryDirectory(prefix="stairpilot-mission-") as tmp:
        rep = os.path.join(tmp, "report.json")
        cmd = [exe, "serve", "--sim", scene, "--seed", str(seed), "--auto-consent", "--auto-start",
               "--exit-when-done", "--headless", "--port", "0", "--report", rep, "--quiet"]
        t0 = time.time()
        try:
            p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout_s)
            rc = p.returncode
            err = p.stderr[-2000:]
        except subprocess.TimeoutExpired:
            rc, err = -1, "timeout"
        wall = time.time() - t0
        r = {}
        if os.path.exists(rep):
            with open(rep) as f:
                r = json.load(f)
        r.update({"scene": scene, "seed_run": seed, "exit_code": rc, "wall_s": wall})
        if not r.get("phase"):
            r["error"] = err
        return r


def fmt(v, d=2):
    return "–" if v is None else f"{v:.{d}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stairpilot", required=True)
    ap.add_argument("--set", choices=["full", "subset"], default="full")
    ap.add_argument("--out")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--timeout", type=float, default=420.0, help="per run [s]")
    ap.add_argument("--jobs", type=int, default=1, help="runs at the same time")
    a = ap.parse_args()
    if a.jobs < 1:
        sys.exit(f"mission_table: --jobs must be at least 1, not {a.jobs}")
    if not os.access(a.stairpilot, os.X_OK):
        sys.exit(f"mission_table: '{a.stairpilot}' is not an executable")
    stairs = STAIRS if a.set == "full" else STAIRS[:1]
    nostairs = NO_STAIRS if a.set == "full" else NO_STAIRS[:1]
    def fly(job):
        scene, seed = job
        print(f"mission: {Path(scene).stem} seed {seed} ...", file=sys.stderr, flush=True)
        r = run_one(a.stairpilot, scene, seed, a.timeout)
        print(f"mission:   {Path(scene).stem} seed {seed}: {r.get('phase')} error {fmt(r.get('final_error_m'), 3)} m, "
              f"prompts {r.get('go_prompts')}, crashed {r.get('crashed')}, {r['wall_s']:.0f} s", file=sys.stderr, flush=True)
        return r

    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        rows = list(pool.map(fly, stairs + nostairs))  # map keeps the table's order
    print("| scene | seed | stairs | phase | go? prompts | 3D targets | target err [m] | final err [m] | crashed | reached | time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {Path(r['scene']).stem} | {r['seed_run']} | {'yes' if r.get('expect_stairs') else 'no'} | {r.get('phase', 'error')} | "
              f"{r.get('go_prompts', '–')} | {r.get('detections', '–')} | {fmt(r.get('target_error_m'), 3)} | "
              f"{fmt(r.get('final_error_m'), 3)} | {r.get('crashed', '–')} | {r.get('reached_top', False)} | {fmt(r.get('duration_s'), 0)} |")
    st = rows[:len(stairs)]
    ns = rows[len(stairs):]
    ok_st = sum(1 for r in st if r.get("reached_top") and not r.get("crashed"))
    prompts_ns = sum(int(r.get("go_prompts", 1) or 0) for r in ns)
    bad_ns = [r for r in ns if not r.get("phase")]
    need = 9 if a.set == "full" and len(st) == 10 else len(st)
    print(f"\nstairs: {ok_st} of {len(st)} within 0.3 m of the true top without a crash (target >= {need}); "
          f"no-stairs: {prompts_ns} go? prompt(s) over {len(ns)} scene(s) (target 0)")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(rows, f, indent=2)
    if a.check:
        ok = ok_st >= need and prompts_ns == 0 and not bad_ns
        sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

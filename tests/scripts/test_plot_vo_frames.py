"""scripts/eval/plot_vo_frames.py: the tracking plot of a `stairpilot vo --frames-out` file."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "eval" / "plot_vo_frames.py"
HEADER = "t,state,tracks,map_tracks,inliers,rms_px,keyframe,map_epoch,yaw_deg\n"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)


def test_counts_the_frames_of_each_state_and_writes_a_png(tmp_path):
    frames = tmp_path / "frames.csv"
    rows = []
    # A turn through +-180 deg, tracking, a loss, a re-initialisation, tracking again.
    for i in range(30):
        state = "tracking" if i < 10 or i >= 25 else ("lost" if i < 15 else "initialising")
        yaw = ((i * 15 + 180) % 360) - 180
        rows.append(f"{i / 30:.6f},{state},{100 - i},{90 - i},{80 - i},0.5,0,1,{yaw:.1f}\n")
    frames.write_text(HEADER + "".join(rows))
    out = tmp_path / "tracking.png"
    r = run("--frames", str(frames), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "initialising 10, lost 5, tracking 15"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_file_that_is_not_a_frames_csv_is_refused_by_name(tmp_path):
    bad = tmp_path / "traj.txt"
    bad.write_text("0.0 1 2 3 0 0 0 1\n")
    r = run("--frames", str(bad), "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2
    assert "traj.txt" in r.stderr and "--frames-out" in r.stderr
    assert not (tmp_path / "x.png").exists()


def test_a_broken_row_names_its_line(tmp_path):
    bad = tmp_path / "frames.csv"
    bad.write_text(HEADER + "0.0,tracking,10,9,8,0.5,0,1,0.0\n0.033,tracking,ten,9,8,0.5,0,1,0.0\n")
    r = run("--frames", str(bad), "--out", str(tmp_path / "x.png"))
    assert r.returncode == 2
    assert "frames.csv:3" in r.stderr

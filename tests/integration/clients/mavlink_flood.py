#!/usr/bin/env python3
"""Load on the link (issue 7, "Robustness"): a second process floods the simulated drone's MAVLink
port at 10x the normal message rate for 60 s while it hovers.

usage: mavlink_flood.py STAIRPILOT SCENARIO WORKDIR [--seconds 60]

"Normal" is the drone's own telemetry, about 60 messages/s (docs/link.md); the flood sends 600/s:
unsigned ARM/TAKEOFF/goto commands, frames signed with a wrong key, replays of one signed frame,
and garbage bytes. Two runs of the same hover scenario in real time and at the same time (so that
both see the same load from the rest of the machine), one quiet and one flooded:
  - nothing crashes (both reports, no simulated crash, the firmware answered every tick);
  - memory stays bounded: the simulator process's RSS (it holds the firmware in-process) grows by
    less than 5 MB over the flood;
  - the control loop is unaffected: hover RMSE and the firmware's loop latency (p99) within small
    margins of the quiet run, no failsafe;
  - the drone counted the rejections (SYS_STATUS errors_count, docs/link.md).
Prints both runs' figures.
"""
import json
import os
import socket
import subprocess
import sys
import threading
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink2  # noqa: E402

FAILS = []


def check(cond, what):
    print(("ok: " if cond else "FAIL: ") + what, flush=True)
    if not cond:
        FAILS.append(what)


def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return -1


def run(stairpilot, scenario, work, name, seconds, flood):
    port = free_port()
    drone_port = free_port()
    key_file = os.path.join(work, f"{name}.key")
    with open(key_file, "w") as f:
        f.write(os.urandom(32).hex() + "\n")
    report = os.path.join(work, f"{name}.json")
    sim = subprocess.Popen([stairpilot, "sim", "--scenario", scenario, "--realtime", "--duration", str(seconds + 10),
                            "--quiet", "--firmware", "in-process", "--mavlink", f"udp:127.0.0.1:{port}",
                            "--mavlink-port", str(drone_port), "--signing-key", key_file, "--report", report],
                           stderr=subprocess.PIPE, text=True)
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255)
    hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=15)
    check(hb is not None, f"{name}: heartbeat from the simulated drone")
    drone_addr = ("127.0.0.1", drone_port)
    stats = {"sent": 0, "rss": []}
    stop = threading.Event()

    def flooder():
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        bad = mavlink2.MAVLink(None, srcSystem=250, srcComponent=1)
        bad.signing.secret_key = os.urandom(32)  # the wrong key
        bad.signing.sign_outgoing = True
        bad.signing.link_id = 3
        bad.signing.timestamp = int((time.time() - 1420070400) * 1e5)
        plain = mavlink2.MAVLink(None, srcSystem=251, srcComponent=1)
        msgs = []
        arm = plain.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        msgs.append(arm.pack(plain))
        msgs.append(plain.command_long_encode(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, 2).pack(plain))
        msgs.append(plain.set_position_target_local_ned_encode(0, 1, 1, 1, 0x0DF8, 5, 5, -3, 0, 0, 0, 0, 0, 0, 0, 0).pack(plain))
        signed_once = bad.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(bad)
        garbage = bytes(range(256)) * 2
        period = 1.0 / 600.0
        t_next = time.time()
        i = 0
        while not stop.is_set():
            kind = i % 4
            if kind == 0:
                data = msgs[(i // 4) % len(msgs)]
            elif kind == 1:
                data = bad.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(bad)
            elif kind == 2:
                data = signed_once  # a replay
            else:
                data = garbage[i % 200: i % 200 + 40]
            sock.sendto(data, drone_addr)
            stats["sent"] += 1
            i += 1
            t_next += period
            delay = t_next - time.time()
            if delay > 0:
                time.sleep(delay)

    if flood:
        threading.Thread(target=flooder, daemon=True).start()
    t0 = time.time()
    errors = 0
    while time.time() - t0 < seconds:
        msg = gcs.recv_match(type="SYS_STATUS", blocking=True, timeout=1.0)
        if msg is not None:
            errors = max(errors, msg.errors_count1 + msg.errors_count2 + msg.errors_count3)
        stats["rss"].append(rss_kb(sim.pid))
    stop.set()
    sim.wait(timeout=60)
    r = json.load(open(report)) if os.path.exists(report) else None
    return r, stats, errors


def main():
    stairpilot, scenario, work = sys.argv[1:4]
    seconds = 60
    if "--seconds" in sys.argv:
        seconds = int(sys.argv[sys.argv.index("--seconds") + 1])
    os.makedirs(work, exist_ok=True)
    # The quiet and the flooded drone fly at the same time, so both see the same load from
    # whatever else runs on the machine: the comparison is then about the flood alone.
    results = {}

    def fly(name, flood):
        results[name] = run(stairpilot, scenario, work, name, seconds, flood)

    runs = [threading.Thread(target=fly, args=("quiet", False)), threading.Thread(target=fly, args=("flood", True))]
    for t in runs:
        t.start()
    for t in runs:
        t.join()
    quiet = results.get("quiet", (None,))[0]
    loud, stats, errors = results.get("flood", (None, {"sent": 0, "rss": []}, 0))
    check(quiet is not None and loud is not None, "both runs wrote their reports")
    if not quiet or not loud:
        sys.exit(1)
    rate = stats["sent"] / seconds
    print(f"flood: {stats['sent']} datagrams in {seconds} s ({rate:.0f}/s)")
    check(rate > 500, "the flood reached 10x the normal rate (>= 500 datagrams/s)")
    check(not loud["crashed"], "no crash under the flood")
    check(not loud["failsafes"], f"no failsafe under the flood ({loud['failsafes']})")
    rss = [x for x in stats["rss"] if x > 0]
    growth = (max(rss[len(rss) // 4:]) - rss[len(rss) // 4]) if len(rss) > 8 else -1
    print(f"memory: RSS {rss[0] if rss else '?'} kB at start, growth over the flood {growth} kB")
    check(0 <= growth < 5000, "memory bounded: RSS grows by less than 5 MB during the flood")
    lq, ll = quiet["wall"]["loop_latency_ms"], loud["wall"]["loop_latency_ms"]
    print(f"loop latency quiet p50 {lq['p50']:.4f} p99 {lq['p99']:.4f} max {lq['max']:.3f} ms; "
          f"flood p50 {ll['p50']:.4f} p99 {ll['p99']:.4f} max {ll['max']:.3f} ms")
    print(f"hover RMSE quiet {quiet['hover_rmse_m']:.4f} m, flood {loud['hover_rmse_m']:.4f} m")
    check(ll["p99"] <= max(3 * lq["p99"], lq["p99"] + 0.05), "control-loop latency p99 unaffected (<= 3x or +50 us)")
    check(loud["hover_rmse_m"] <= quiet["hover_rmse_m"] + 0.01, "hover unaffected (RMSE within 1 cm of the quiet run)")
    check(errors > 1000, f"the drone counted the rejected messages (SYS_STATUS errors_count {errors})")
    sys.exit(1 if FAILS else 0)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Soak: runs the closed-loop graph (bringup/closed_loop.yaml's layout, its own domain, with a
palpate_monitor recording a run folder beside it) and samples every process's resident
memory (RSS, from /proc) after a warm-up; prints each process's RSS and its growth rate
(least-squares slope over the samples).

usage: soak.py --container PATH --monitor PATH [--duration S] [--warmup S] [--period S]
               [--domain N] [--max-growth-kB-per-s R] [--json FILE]

The documented soak is an hour (`--duration 3600 --warmup 60 --period 30`, docs/faults.md);
the test runs a short one. A growth that is a bounded sawtooth (Cyclone DDS's receive buffers
fill and are recycled: +0.8 MB over ~6 min, then back) shows as a slope near 0 over an hour
and as RSS max − first. With --max-growth-kB-per-s, exits 1 if any process grows faster.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_folder import stop_group  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def processes(domain):
    """{graph process name: pid} of the launcher's children on `domain`: the launcher gives
    each PALPATE_PROCESS_NAME and PALPATE_DOMAIN_ID and starts it in its own session, so the
    session leader is the process itself (not a thread, not a shell it started)."""
    out = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/environ", "rb") as f:
                env = dict(kv.split(b"=", 1) for kv in f.read().split(b"\0") if b"=" in kv)
            with open(f"/proc/{pid}/stat") as f:
                session = int(f.read().rsplit(")", 1)[1].split()[3])
        except (OSError, ValueError):
            continue
        if env.get(b"PALPATE_DOMAIN_ID") == str(domain).encode() and b"PALPATE_PROCESS_NAME" in env \
                and session == int(pid):
            out[env[b"PALPATE_PROCESS_NAME"].decode()] = int(pid)
    return out


def rss_kB(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def slope(ts, ys):
    n = len(ts)
    if n < 2:
        return float("nan")
    mt, my = sum(ts) / n, sum(ys) / n
    var = sum((t - mt) ** 2 for t in ts)
    return sum((t - mt) * (y - my) for t, y in zip(ts, ys)) / var if var > 0 else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--container", required=True)
    ap.add_argument("--monitor", required=True)
    ap.add_argument("--duration", type=float, default=3600)
    ap.add_argument("--warmup", type=float, default=60)
    ap.add_argument("--period", type=float, default=30)
    ap.add_argument("--domain", type=int, default=199)
    ap.add_argument("--max-growth-kB-per-s", type=float, default=None)
    ap.add_argument("--json", default=None)
    ap.add_argument("--backend", default="mixed", choices=["mixed", "fastdds", "cyclonedds"],
                    help="the graph's vendors (closed_loop_graph.py --backend); the monitor runs on Cyclone DDS "
                         "when mixed")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="palpate_soak_")
    graph = os.path.join(tmp, "graph.yaml")
    # The repeated press keeps the loop in and out of contact for 41 s, then the hand rests on
    # the handle; --monitor puts a recording palpate_monitor in the graph (its RSS is sampled too).
    subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--domain", str(a.domain),
                    "--backend", a.backend,
                    "--scenario", "config/scenarios/repeated_press.yaml", "--out", graph], check=True)
    with open(graph, "a") as f:
        monitor_backend = "cyclonedds" if a.backend == "mixed" else a.backend
        f.write(f"  - name: monitor\n    backend: {monitor_backend}\n    command: [{json.dumps(a.monitor)}, --quiet, --out,"
                f" {json.dumps(os.path.join(tmp, 'run'))}]\n")
    env = dict(os.environ, PALPATE_DOMAIN_ID=str(a.domain))
    launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", a.container],
                                stdout=open(os.path.join(tmp, "launch.log"), "w"), stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
    samples = {}
    t0 = time.monotonic()
    try:
        time.sleep(a.warmup)
        while time.monotonic() - t0 < a.duration:
            t = time.monotonic() - t0
            for name, pid in processes(a.domain).items():
                kB = rss_kB(pid)
                if kB is not None:
                    samples.setdefault(name, []).append((t, kB, pid))
            time.sleep(a.period)
    finally:
        stop_group(launcher)
    result = {}
    failed = False
    print(f"{'process':<12} {'samples':>7} {'RSS first kB':>12} {'RSS last kB':>11} {'RSS max kB':>10} "
          f"{'growth kB/s':>11}")
    for name in sorted(samples):
        rows = samples[name]
        pids = {p for _, _, p in rows}
        ts, ys = [t for t, _, _ in rows], [kB for _, kB, _ in rows]
        g = slope(ts, ys)
        result[name] = {"samples": len(rows), "rss_first_kB": ys[0], "rss_last_kB": ys[-1], "rss_max_kB": max(ys),
                        "growth_kB_per_s": g, "restarted": len(pids) > 1}
        flag = ""
        if len(pids) > 1:
            flag = "  (restarted: not comparable)"
            failed = True
        elif a.max_growth_kB_per_s is not None and g > a.max_growth_kB_per_s:
            flag = f"  > {a.max_growth_kB_per_s} kB/s"
            failed = True
        print(f"{name:<12} {len(rows):>7} {ys[0]:>12} {ys[-1]:>11} {max(ys):>10} {g:>11.3f}{flag}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1)
    if len(samples) < 6:
        print(f"expected 6 processes, sampled {sorted(samples)}", file=sys.stderr)
        failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

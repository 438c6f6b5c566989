#!/usr/bin/python3
"""The loop at 1 kHz, measured (issue 12): runs closed-loop graphs one after the other, each
for --duration seconds after a warm-up, with a palpate_monitor per pair recording the
components' status, and prints per graph and pair:

  contacts/1000 poses  collision's queries (its status cycles) per 1000 PSM states published
                       (psm_sim's cycles), over the measured span: what the hand-off loses
  latency p50 / p99    mtm_control's status windows (1 s each: MTM sample → teleop → PSM →
                       contact → effort command, from stamps): the median of the windows'
                       medians and of their p99s
  worst window         the largest window p99
  deadline misses      mtm_sim's and psm_sim's missed update periods per cycle (%)

usage: loop_bench.py --container PATH --monitor PATH [--duration S] [--warmup S]
                     [--configs multi,composed,multi-rt,composed-rt,..] [--arms 1,2] [--domain N]
                     [--hop-trace PATH] [--json FILE] [--floor]

--floor: first the machine's own floor for the same duration — cyclictest (rt-tests) with two
SCHED_FIFO 50 threads waking every 1 ms: the share of wake-ups 0.5 ms or more late (the loop's
deadline miss), those 5 ms or more late, the largest.

--hop-trace install/palpate/bin/palpate_hop_trace: also watches pair 1's loop hop by hop over
the measured span and prints its table (MTM sample → teleop → PSM → contact → effort; its
five subscriptions are one more load on the machine, so its runs are not the figure runs).

A config is `multi` (one process per component) or `composed` (one process), `-rt` adding
SCHED_FIFO and mlockall per loop process (tools/closed_loop_graph.py --realtime), `-500` the
arms at the paper's 500 Hz (e.g. `multi-rt-500`), `-ports` the scene with two ribs at the port
(config/scenes/port_ribs.yaml) and the shaft-pressing scenario (config/scenarios/shaft_rib.yaml)
with the tip's SPR only, `-shaft` the same with 12 spheres along the shaft (the shaft's cost:
`--configs multi-rt-ports,multi-rt-shaft`), `-pin` (with `-rt`) CPU affinity per process
(tools/closed_loop_graph.py --pin: mtm, control, teleop on CPU 0, psm and collision on CPU 1;
composed, a CPU per pair), `-fast` / `-cyclone` every process on Fast DDS / Cyclone DDS (the
default mixes them), `-secure` that graph with DDS-Security (a keystore made for the run,
permissions from its ports, the observer as /palpate/monitor: docs/security.md; e.g.
`--configs multi-rt-fast,multi-rt-fast-secure,multi-rt-cyclone,multi-rt-cyclone-secure`). Targets
(issue 12, this 2-core machine): contacts ≥ 999 composed and ≥ 995 multi-process per 1000
poses, latency p99 ≤ 2.3 ms composed and ≤ 3 ms multi-process, worst window ≤ 5 ms, deadline
misses < 0.1 %; the same with both pairs. Nothing else may run on the machine meanwhile
(docs/faults.md: another load changes the loop's figures). Figures: docs/benchmarks.md.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_folder import read_csv, stop, stop_group  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAIRS = {1: [("", "")], 2: [("MTMR_PSM1", ""), ("MTML_PSM2", "_l")]}


def cycles_between(status, name, t0, t1):
    """A component's cycles counted between its first status at or after t0 and its last
    before t1, and the span between those two statuses, by the statuses' own stamps (the
    observing monitor runs below a real-time loop and may get them late, in bursts)."""
    rows = [(float(s["t_stamp_s"]), int(s["cycles"]), int(s["deadline_misses"])) for s in status
            if s["name"] == name and t0 <= float(s["t_stamp_s"]) <= t1]
    if len(rows) < 2:
        return None
    return rows[-1][1] - rows[0][1], rows[-1][2] - rows[0][2], rows[-1][0] - rows[0][0]


def figures(status, sfx, t0, t1):
    psm = cycles_between(status, "psm_sim" + sfx, t0, t1)
    col = cycles_between(status, "collision" + sfx, t0, t1)
    mtm = cycles_between(status, "mtm_sim" + sfx, t0, t1)
    lat = [(float(s["latency_median_s"]), float(s["latency_p99_s"])) for s in status
           if s["name"] == "mtm_control" + sfx and t0 <= float(s["t_stamp_s"]) <= t1 and float(s["latency_p99_s"]) > 0]
    if not (psm and col and mtm and lat):
        return {"error": "too few status samples"}
    return {
        # Rates, each over its own component's status span (the statuses come at different
        # moments): counts over unequal spans would compare a second's worth more or less.
        "contacts_per_1000_poses": 1000.0 * (col[0] / col[2]) / (psm[0] / psm[2]) if psm[0] else float("nan"),
        "pose_rate_hz": psm[0] / psm[2],
        "latency_p50_ms": statistics.median(m for m, _ in lat) * 1e3,
        "latency_p99_ms": statistics.median(p for _, p in lat) * 1e3,
        "worst_window_ms": max(p for _, p in lat) * 1e3,
        "deadline_miss_pct": 100.0 * (mtm[1] + psm[1]) / max(1, mtm[0] + psm[0]),
        "windows": len(lat),
    }


def run(container, monitor, config, arms, duration, warmup, domain, hop_trace=None):
    composed, rt, rate = config.startswith("composed"), "-rt" in config, 500 if "-500" in config else 1000
    backend = "cyclonedds" if "-cyclone" in config else "fastdds" if ("-fast" in config or "-secure" in config) else "mixed"
    shaft, pin = "-shaft" in config, "-pin" in config
    ports = shaft or "-ports" in config
    scene = ["--scene", "config/scenes/port_ribs.yaml"] if ports else []
    scenario = "config/scenarios/shaft_rib.yaml" if ports else "config/scenarios/repeated_press.yaml"
    tmp = tempfile.mkdtemp(prefix=f"palpate_bench_{config}_{arms}_")
    graph = os.path.join(tmp, "graph.yaml")
    cli = os.path.join(os.path.dirname(monitor), "palpate")
    keystore = os.path.join(tmp, "keystore")
    secure = ["--secure", keystore] if "-secure" in config else []
    if secure:
        subprocess.run([cli, "security", "create-keystore", keystore], check=True, capture_output=True)
    subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--domain", str(domain),
                    "--arms", str(arms), "--rate", str(rate), "--scenario", scenario, "--shaft", "12" if shaft else "0",
                    "--backend", backend, "--out", graph] + scene + secure +
                   (["--composed"] if composed else []) + (["--realtime"] if rt else []) + (["--pin"] if pin else []), check=True)
    env = dict(os.environ, PALPATE_DOMAIN_ID=str(domain))
    if backend != "mixed":
        env["PALPATE_DDS_BACKEND"] = backend
    if secure:
        subprocess.run([cli, "security", "create-permissions", keystore, graph, "--container", container], check=True,
                       capture_output=True)
        env.update(ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce", ROS_SECURITY_KEYSTORE=keystore,
                   ROS_SECURITY_ENCLAVE_OVERRIDE="/palpate/monitor")
    # One observer is enough for the status (shared topic); it records pair 1's contacts too.
    # Secured beside a real-time loop it runs real-time too, below the loop (as ./bringup/demo's
    # does): at the default policy it fell behind, decrypting every sample. Unsecured it stays
    # at the default policy, as in the figures measured before it had the option.
    obs = subprocess.Popen([monitor, "--out", os.path.join(tmp, "observer"), "--quiet", "--duration",
                            str(warmup + duration + 30)] + (["--pair", "MTMR_PSM1"] if arms == 2 else []) +
                           (["--realtime", "10"] if rt and secure else []),
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", container],
                                stdout=open(os.path.join(tmp, "launch.log"), "w"), stderr=subprocess.STDOUT,
                                env=env, start_new_session=True)
    try:
        time.sleep(3 + warmup)
        t0 = time.time()
        hops = None
        if hop_trace:
            contact = "/palpate/MTMR_PSM1/contact" if arms == 2 else "/palpate/contact"
            hops = subprocess.run([hop_trace, "--duration", str(duration), "--contact", contact,
                                   "--backend", "cyclonedds"], env=env, capture_output=True, text=True,
                                  timeout=duration + 60).stdout
        else:
            time.sleep(duration)
        t1 = time.time()
    finally:
        stop_group(launcher)
        stop(obs)
    status = read_csv(os.path.join(tmp, "observer", "status.csv"))
    with open(os.path.join(tmp, "launch.log")) as f:
        log = f.read()
    out = []
    for pair, sfx in PAIRS[arms]:
        r = {"config": config, "arms": arms, "pair": pair or "MTMR_PSM1", "dir": tmp,
             "realtime_refused": "refused" in log}
        r.update(figures(status, sfx, t0, t1))
        out.append(r)
    if hops:
        out[0]["hops"] = hops
    return out


def floor(duration):
    """The machine's own floor: cyclictest (rt-tests) with two SCHED_FIFO 50 threads (the loop's
    two servo clocks, at the arms' priority) waking every 1 ms, memory locked, nothing else on
    the loop. Per thread: the share of wake-ups 0.5 ms or more late (what the loop counts as a
    deadline miss: a period over 1.5 ms), the count 5 ms or more late, the largest lateness."""
    out = subprocess.run(["cyclictest", "-m", "-p", "50", "-t", "2", "-i", "1000", "-D", str(int(duration)), "-q",
                          "-h", "6000"], capture_output=True, text=True, timeout=duration + 60).stdout
    rows = [line.split() for line in out.splitlines() if line[:1].isdigit()]
    tag = lambda key: [int(v) for v in next(l for l in out.splitlines() if l.startswith("# " + key)).split(":")[1].split()]  # noqa: E731
    overflows, largest = tag("Histogram Overflows"), tag("Max Latencies")
    figures = []
    for k in range(2):
        total = sum(int(r[1 + k]) for r in rows) + overflows[k]
        late = sum(int(r[1 + k]) for r in rows if int(r[0]) >= 500) + overflows[k]
        very = sum(int(r[1 + k]) for r in rows if int(r[0]) >= 5000) + overflows[k]
        figures.append((100.0 * late / max(1, total), very, largest[k] / 1000.0, total))
    return figures


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--container", required=True)
    ap.add_argument("--monitor", required=True)
    ap.add_argument("--duration", type=float, default=60)
    ap.add_argument("--warmup", type=float, default=8)
    ap.add_argument("--configs", default="multi,composed,multi-rt,composed-rt")
    ap.add_argument("--arms", default="1")
    ap.add_argument("--domain", type=int, default=229)
    ap.add_argument("--hop-trace", default=None, metavar="PATH")
    ap.add_argument("--json", default=None)
    ap.add_argument("--floor", action="store_true",
                    help="first measure the machine's own wake-up latency (cyclictest, same duration)")
    a = ap.parse_args()
    rows = []
    if a.floor:
        for k, (pct, very, largest, total) in enumerate(floor(a.duration)):
            print(f"machine floor, cyclictest thread {k}: {pct:.3f} % of {total} wake-ups ≥ 0.5 ms late, "
                  f"{very} ≥ 5 ms, largest {largest:.2f} ms", flush=True)
        print()
    print("| graph | arms | pair | poses/s | contacts/1000 poses | latency p50 ms | p99 ms | worst window ms |"
          " deadline misses % |")
    print("|---|---|---|---|---|---|---|---|---|")
    for arms in (int(x) for x in a.arms.split(",")):
        for config in a.configs.split(","):
            for r in run(a.container, a.monitor, config, arms, a.duration, a.warmup, a.domain, a.hop_trace):
                rows.append(r)
                if "error" in r:
                    print(f"| {config} | {arms} | {r['pair']} | {r['error']} ({r['dir']}) |||||")
                else:
                    print(f"| {config} | {arms} | {r['pair']} | {r['pose_rate_hz']:.0f} | {r['contacts_per_1000_poses']:.1f} |"
                          f" {r['latency_p50_ms']:.2f} | {r['latency_p99_ms']:.2f} | {r['worst_window_ms']:.2f} |"
                          f" {r['deadline_miss_pct']:.3f} |" + (" (real-time refused)" if r["realtime_refused"] else ""),
                          flush=True)
                if r.get("hops"):
                    print("\n" + r["hops"])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()

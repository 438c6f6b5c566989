#!/usr/bin/python3
"""One loop topic across an impaired link, without the rest of the loop: psm_sim alone on
host `pub` (Fast DDS, PALPATE_TRANSPORT=network), `palpate topic hz /PSM1/measured_cp` on
host `sub` once per reader vendor, for each impairment of tools/hosts.py (palpate_netem for
delay, jitter, duplication and reordering; nftables for loss). It separates what a link does
to a 1 kHz best-effort stream (out-of-order samples are dropped by both vendors' readers:
keep-last 1 takes the newest) from what the whole graph on two shared cores adds to it
(tools/hosts.py, docs/network.md). Needs root.

usage: link_probe.py [--cases none,delay2,...] [--duration S] [--domain N] [--json FILE]
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hosts as hosts_tool  # noqa: E402
from run_folder import stop_group  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = dict(hosts_tool.CASES, none={}, delay2_steady={"delay_ms": 2})


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="none,delay2_steady,delay2,delay10,reorder,dup,loss5")
    ap.add_argument("--duration", type=float, default=6.0, help="seconds per reader per case")
    ap.add_argument("--domain", type=int, default=228)
    ap.add_argument("--prefix", default=os.path.join(ROOT, "install", "palpate"))
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    for c in a.cases.split(","):
        if c not in CASES:
            ap.error(f"unknown case {c!r}: one of {', '.join(CASES)}")
    netem = os.path.join(a.prefix, "lib", "palpate", "palpate_netem")
    container = os.path.join(a.prefix, "lib", "palpate", "palpate_container")
    cli = os.path.join(a.prefix, "bin", "palpate")
    tmp = tempfile.mkdtemp(prefix="palpate_link_probe_")
    env = dict(os.environ, PALPATE_DOMAIN_ID=str(a.domain), PALPATE_TRANSPORT="network")
    hosts = hosts_tool.Hosts(names=("pub", "sub")).up()
    pub, rows = None, []
    try:
        graph = os.path.join(tmp, "pub.yaml")
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--domain",
                        str(a.domain), "--processes", "psm", "--out", graph], check=True)
        pub = subprocess.Popen(hosts.cmd("pub", [os.path.join(ROOT, "bringup", "launch"), graph, "--container",
                                                 container]),
                               stdout=open(os.path.join(tmp, "pub.log"), "w"), stderr=subprocess.STDOUT, env=env,
                               start_new_session=True)
        time.sleep(3)
        print("| case | reader | rate (Hz), each second | longest gap (ms) |\n|---|---|---|---|")
        for case in a.cases.split(","):
            hosts.impair(netem, **CASES[case])
            for backend in ("fastdds", "cyclonedds"):
                r = subprocess.run(hosts.cmd("sub", [cli, "topic", "hz", "/PSM1/measured_cp", "--backend", backend,
                                                     "--duration", str(a.duration)]),
                                   capture_output=True, text=True, env=env, timeout=a.duration + 30)
                # The first two seconds hold discovery and the reader's start.
                rates = [float(x) for x in re.findall(r"rate ([0-9.]+) Hz", r.stdout)][2:]
                gaps = [float(x) for x in re.findall(r"max ([0-9.]+) ms", r.stdout)][2:]
                rows.append({"case": case, "reader": backend, "rates_hz": rates, "longest_gap_ms": max(gaps, default=None)})
                print(f"| {case} | {backend} | {', '.join(f'{x:.0f}' for x in rates) or 'none'} | "
                      f"{max(gaps) if gaps else float('nan'):.1f} |", flush=True)
            hosts.clear()
    finally:
        if pub:
            stop_group(pub)
        hosts.down()
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()

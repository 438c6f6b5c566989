#!/usr/bin/python3
"""What the live view costs the haptic loop: the closed loop of the demo (mixed vendors, one
process per component), recorded by palpate_monitor, in three conditions run one after the
other on the same machine:

  none     no view process
  idle     the view running, no client
  clients  the view with its page open in headless Chromium and a Foxglove client
           (Foxglove's @foxglove/ws-protocol, tests/checkers/view_live_check.mjs --all)
           subscribed to every channel and decoding everything, at normal priority: on this
           2-core machine the clients themselves compete with the loop for the cores
  clients_nice19  the same clients at nice 19 (as if on another machine, or a user's
           browser at a lower priority): what the view's serving costs the loop
  browser, foxglove  one of the two clients alone, at nice 19
  browser_idle  the browser alone, under SCHED_IDLE (chrt --idle)

Prints, per condition and run: the contact rate, the loop latency (mtm_control's status
windows: median and p99), MTM sample → contact at the monitor, what the Foxglove client
received, and the CPU the view process and the clients used (% of one core). Not a test (the machine is shared and noisy): docs/view.md has its figures.

usage: view_cost.py [--install DIR] [--duration S] [--runs N] [--conditions none,idle,...]
"""
import argparse
import json
import os
import re
import socket
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
DOMAIN = 85
SETTLE_S = 6.0  # clients start (page load, shader compilation) before the measured window


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def summary_figures(text):
    f = {}
    m = re.search(r"contact samples: \d+ over [\d.]+ s \((\d+) Hz\)", text)
    f["contact_hz"] = int(m.group(1)) if m else None
    m = re.search(r"loop latency .*?: median ([\d.]+) ms, p99 ([\d.]+) ms", text)
    f["loop_median_ms"], f["loop_p99_ms"] = (float(m.group(1)), float(m.group(2))) if m else (None, None)
    m = re.search(r"MTM sample -> contact at the monitor: median ([\d.]+) ms, p99 ([\d.]+) ms", text)
    f["contact_median_ms"], f["contact_p99_ms"] = (float(m.group(1)), float(m.group(2))) if m else (None, None)
    return f


def cpu_s(pid):
    """User + system CPU seconds of a process and its threads (0 if it is gone)."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except OSError:
        return 0.0


def tree_cpu_s(root_pid):
    """CPU seconds of a process and its live descendants (Chromium's renderer, GPU, ...)."""
    total, todo = 0.0, [root_pid]
    while todo:
        pid = todo.pop()
        total += cpu_s(pid)
        try:
            with open("/proc/%d/task/%d/children" % (pid, pid)) as f:
                todo += [int(c) for c in f.read().split()]
        except OSError:
            pass
    return total


def view_pid():
    r = subprocess.run(["pgrep", "-f", r"palpate_container --spec \S*/view\.yaml"], capture_output=True, text=True)
    pids = [int(p) for p in r.stdout.split()]
    return pids[0] if pids else None


def run(condition, install, duration_s):
    tmp = tempfile.mkdtemp(prefix="palpate_view_cost_")
    port = free_port()
    graph = os.path.join(tmp, "graph.yaml")
    cmd = ["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--domain", str(DOMAIN), "--out", graph]
    if condition != "none":
        cmd += ["--view", str(port)]
    subprocess.run(cmd, check=True)
    env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN))
    container = os.path.join(install, "lib", "palpate", "palpate_container")
    log = open(os.path.join(tmp, "launch.log"), "w")
    launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", container],
                                stdout=log, stderr=subprocess.STDOUT, env=env)
    extra = []
    client = None
    try:
        pid = None
        if condition != "none":
            for _ in range(100):
                pid = view_pid()
                if pid:
                    break
                time.sleep(0.1)
        if condition != "none" and condition != "idle":
            nice = [] if condition == "clients" else ["nice", "-n", "19"]
            if condition == "browser_idle":
                nice = ["chrt", "--idle", "0"]  # SCHED_IDLE: only what the loop leaves
            for _ in range(100):
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1).close()
                    break
                except OSError:
                    time.sleep(0.2)
            profile = tempfile.mkdtemp(prefix="palpate_view_cost_chromium_")
            if condition != "foxglove":
                extra.append(subprocess.Popen(
                    nice + ["/usr/bin/chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                            "--no-first-run", "--disable-background-networking", "--disable-component-update",
                            "--disable-sync", "--user-data-dir=" + profile, "--window-size=1280,800",
                            "http://127.0.0.1:%d/" % port],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
            if not condition.startswith("browser"):
                client = subprocess.Popen(nice + ["node", os.path.join(ROOT, "tests", "checkers", "view_live_check.mjs"),
                                                  "ws://127.0.0.1:%d" % port, "--all", "--duration", str(duration_s + SETTLE_S + 5)],
                                          stdout=subprocess.PIPE, text=True)
        clients = extra + ([client] if client else [])
        if clients:
            time.sleep(SETTLE_S)  # measure the steady state, not the browser's start-up
        cpu0 = {"view": cpu_s(pid) if pid else 0.0, "clients": sum(tree_cpu_s(p.pid) for p in clients)}
        t0 = time.time()
        monitor = os.path.join(install, "bin", "palpate_monitor")
        subprocess.run([monitor, "--out", tmp, "--duration", str(duration_s), "--from-first", "--quiet"], env=env,
                       stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, timeout=duration_s + 90)
        wall = time.time() - t0
        with open(os.path.join(tmp, "summary.txt")) as f:
            figures = summary_figures(f.read())
        if pid:
            figures["view_cpu_pct"] = round(100 * (cpu_s(pid) - cpu0["view"]) / wall)
        if clients:
            figures["clients_cpu_pct"] = round(100 * (sum(tree_cpu_s(p.pid) for p in clients) - cpu0["clients"]) / wall)
        if client:
            out, _ = client.communicate(timeout=60)
            r = json.loads([l for l in out.splitlines() if l.startswith("{")][-1])
            total = sum(t["count"] for t in r["topics"].values())
            figures["foxglove_topics"] = len(r["topics"])
            figures["foxglove_msgs_per_s"] = round(total / (duration_s + SETTLE_S + 5))
        return figures
    finally:
        for p in extra:  # Chromium's helper processes outlive their parent: kill the group
            try:
                os.killpg(p.pid, 9)
            except OSError:
                pass
        if client and client.poll() is None:
            client.kill()
        launcher.send_signal(2)
        launcher.wait(timeout=30)
        log.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--install", default=os.path.join(ROOT, "install", "palpate"))
    ap.add_argument("--duration", type=float, default=18)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--conditions", default="none,idle,clients,clients_nice19")
    a = ap.parse_args()
    print("| condition | run | contacts (Hz) | loop latency median / p99 (ms) | MTM sample → contact median / p99 (ms) | Foxglove client | view CPU | clients CPU |")
    print("|---|---|---|---|---|---|---|---|")
    for r in range(a.runs):
        for condition in a.conditions.split(","):
            f = run(condition, a.install, a.duration)
            fox = "%d topics, %d msg/s" % (f["foxglove_topics"], f["foxglove_msgs_per_s"]) if "foxglove_topics" in f else "—"
            pct = lambda k: "%d %%" % f[k] if k in f else "—"
            print("| %s | %d | %s | %s / %s | %s / %s | %s | %s | %s |" % (
                condition, r + 1, f["contact_hz"], f["loop_median_ms"], f["loop_p99_ms"], f["contact_median_ms"],
                f["contact_p99_ms"], fox, pct("view_cpu_pct"), pct("clients_cpu_pct")), flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""The closed loop as hostile.input launches it, then PASSES passes of hostile_publisher CASES
(default 4, huge): every process's RSS after each pass, with its [heap] RSS (h) and that of
anonymous mappings >= 1 MiB (m: other malloc arenas, mmapped blocks). docs/hostile_input.md.
TRACE=LIB.so preloads a live-allocation tracer (not part of palpate) and sends it SIGUSR2 at the end.

usage: tests/hostile/rss_per_pass.py [PASSES [CASE,CASE..]]   (DOM=N for the domain, default 197)"""
import os, signal, subprocess, sys, tempfile, time
ROOT = "/work/main"
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.join(ROOT, "tests", "hostile"))
import soak
from run_folder import force, read_csv, stop, stop_group
from test_hostile_input import LOOPBACK
B = os.path.join(ROOT, "build/palpate")
CONTAINER = f"{B}/components/container/palpate_container"
MONITOR = f"{B}/components/cli/palpate_monitor"
HOSTILE = f"{B}/tests/hostile_publisher"
DOMAIN = int(os.environ.get("DOM", "197"))
PASSES = int(sys.argv[1]) if len(sys.argv) > 1 else 4
CASES = sys.argv[2].split(",") if len(sys.argv) > 2 else ["huge"]

def smaps(pid):
    heap = big = small = 0
    cur = None
    try:
        with open(f"/proc/{pid}/smaps") as f:
            for line in f:
                parts = line.split()
                if "-" in parts[0] and len(parts) >= 5 and ":" in parts[3]:
                    a, b = (int(x, 16) for x in parts[0].split("-"))
                    path = parts[5] if len(parts) > 5 else ""
                    cur = (path, b - a)
                elif parts[0] == "Rss:" and cur:
                    kb = int(parts[1]); path, size = cur
                    if path == "[heap]": heap += kb
                    elif path == "" and size >= 1 << 20: big += kb
                    elif path == "": small += kb
    except OSError:
        pass
    return heap, big, small

tmp = tempfile.mkdtemp(prefix="palpate_passes_")
graph = os.path.join(tmp, "graph.yaml")
subprocess.run(["/usr/bin/python3", f"{ROOT}/tools/closed_loop_graph.py", "--sensed", "--domain", str(DOMAIN),
                "--scenario", "config/scenarios/repeated_press.yaml", "--out", graph], check=True, cwd=ROOT)
env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN), CYCLONEDDS_URI=LOOPBACK)
lenv = dict(env)
if os.environ.get("TRACE"): lenv["LD_PRELOAD"] = os.environ["TRACE"]
log = open(os.path.join(tmp, "launch.log"), "w")
obs = os.path.join(tmp, "observer")
observer = subprocess.Popen([MONITOR, "--out", obs, "--quiet", "--duration", "300"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
launcher = subprocess.Popen([f"{ROOT}/bringup/launch", graph, "--container", CONTAINER], stdout=log,
                            stderr=subprocess.STDOUT, env=lenv, start_new_session=True, cwd=ROOT)
try:
    deadline = time.monotonic() + 40
    while time.monotonic() < deadline:
        if len(soak.processes(DOMAIN)) >= 7 and any(force(w) > 1.0 for w in read_csv(os.path.join(obs, "wrench.csv"))):
            break
        time.sleep(0.5)
    time.sleep(2.0)
    pids = soak.processes(DOMAIN)
    names = sorted(pids)
    rows = [("warm", {n: (soak.rss_kB(pids[n]),) + smaps(pids[n]) for n in names})]
    for i in range(PASSES):
        for case in CASES:
            r = subprocess.run([HOSTILE, str(DOMAIN), case, "2.5"], capture_output=True, text=True, timeout=60, env=env)
            sys.stderr.write(f"pass {i+1} {case}: ended {time.monotonic():.3f} {r.stdout.strip()}\n")
            time.sleep(1.3)
        rows.append((f"pass{i+1}", {n: (soak.rss_kB(pids[n]),) + smaps(pids[n]) for n in names}))
    print(f"{'':10s}" + "".join(f"{r[0]:>24s}" for r in rows))
    for n in names:
        print(f"{n:10s}" + "".join(f"{r[1][n][0]:>8d} h{r[1][n][1]:>6d} m{r[1][n][2]:>6d}" for r in rows))
    print("(RSS kB; h = [heap] RSS, m = anonymous mappings >= 1 MiB RSS)")
    print("alive:", soak.processes(DOMAIN) == pids)
    if os.environ.get("TRACE"):
        for n in names: os.kill(pids[n], signal.SIGUSR2); print(n, pids[n])
        time.sleep(1)
finally:
    stop_group(launcher)
    stop(observer)

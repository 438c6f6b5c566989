#!/usr/bin/python3
"""The closed loop across hosts: Linux network namespaces made here, joined by a bridge, each
with its own address in a private subnet, and impairments (loss, delay, jitter, duplication,
reordering) on their links. Nothing touches the machine's own interfaces: every address, rule
and program lives in the namespaces, which are deleted at the end.

usage: hosts.py --container PATH --monitor PATH [--netem PATH] [--layout three|one]
                [--scenario FILE] [--cases a,b,..] [--presses N] [--loop-qos loop|reliable]
                [--input-deadline S] [--domain N] [--json FILE]

Hosts (--layout three, a dVRK's deployment):
  console  mtm_sim + mtm_control + teleop (Fast DDS, Cyclone DDS, Cyclone DDS)
  patient  psm_sim + collision + perception + camera (Fast DDS, Fast DDS, Fast DDS, Cyclone DDS)
  monitor  the live view (Cyclone DDS); recorder and `palpate topic` are run there by the test
--layout one puts every process on the console host (the same transport, no hop): the
single-host figures beside the three-host ones.

PALPATE_TRANSPORT=network on every host: each process sees only its namespace's lo and eth0.
Discovery is the vendors' default multicast (SPDP on 239.255.0.1) over the bridge, which
forwards it like a switch; a route for 224.0.0.0/4 on eth0 gives it a way out (a namespace has
no default route). Multicast rather than configured peers: that is what a dVRK lab's flat
subnet gives both vendors with no per-host configuration, and what a ROS 2 user would have.

Impairments (on what each host receives from the others; a case applies to every host):
  loss      nftables in each host's namespace drops N % of the frames arriving on eth0 from
            another host at random (`numgen random mod 100 < N`), before reassembly (priority
            -450): a fragmented datagram is lost if any of its frames is, as on a wire.
  delay     an iptables NFQUEUE rule (mangle PREROUTING) hands each host's incoming UDP from
  dup       the others to palpate_netem (tests/network/palpate_netem.cpp, SCHED_FIFO), which
  reorder   holds it D ± J ms, delivers P % twice, or holds P % X ms more; this kernel has no
            netem qdisc and no nftables queue/dup statements.
Only what crosses hosts is impaired: a host's own multicast, looped back to its own readers,
carries its own source address and is left alone. A one-way delay D per link gives the loop
(console → patient → console) 2D more round trip.

Cases (--cases; each on one press of config/scenarios/press_and_hold.yaml, the press after it
clean, to see the loop recover): loss1, loss5, loss20, delay2 (2 ± 1 ms), delay10 (10 ± 3 ms),
dup (10 % duplicated), reorder (10 % held 3 ms more, overtaken by the next ones).

Figures (JSON per press, from an observer palpate_monitor on the console host, which sees
mtm_control's commands and the handle without a hop, and mtm_control's status windows):
  max_force_N, non_finite, contact_rate_hz (contacts reaching the console in the hold),
  latency_median_ms / latency_p99_ms (MTM sample → teleop → PSM → contact → effort command),
  peak_force_N, hold_pp_early_mm / hold_pp_late_mm (handle z peak-to-peak 1.5–3 s and 5–6.5 s
  after the handle passed halfway down: early and late in the 6 s hold), max_penetration_mm.
A press is the handle below halfway down its stroke (Presses), whatever the force does.
Needs root (ip netns, nft, iptables); --netem defaults to the install's lib/palpate/palpate_netem.
"""
import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_folder import force, read_csv, stop_group  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOSTS = ("console", "patient", "monitor")
PROCESSES = {"console": "mtm,control,teleop", "patient": "psm,collision,camera,perception", "monitor": "view"}
NETEM_MARK = 7
# The loop's topics that cross between console and patient side.
LOOP_TOPICS = ("/PSM1/servo_cp", "/PSM1/measured_cp", "/palpate/contact")
HOLD_FROM_S, HOLD_TO_S = 1.5, 6.5   # the hold, from the handle's halfway crossing (Presses)
CASES = {
    "loss1": {"loss_pct": 1}, "loss5": {"loss_pct": 5}, "loss20": {"loss_pct": 20},
    "delay2": {"delay_ms": 2, "jitter_ms": 1}, "delay10": {"delay_ms": 10, "jitter_ms": 3},
    "dup": {"duplicate_pct": 10}, "reorder": {"reorder_pct": 10, "reorder_ms": 3},
}


def sh(*cmd):
    r = subprocess.run(list(cmd), capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(" ".join(cmd) + ": " + (r.stderr or r.stdout).strip())
    return r.stdout


class Hosts:
    """Network namespaces <tag>_<host> with eth0 at 10.232.<net>.<i>/24, joined by a bridge in
    <tag>_switch."""

    def __init__(self, names=HOSTS, tag=None, net=None):
        self.tag = tag or "pp%d" % (os.getpid() % 100000)
        self.net = net if net is not None else os.getpid() % 250
        self.names = list(names)
        self.ns = {h: "%s_%s" % (self.tag, h) for h in self.names}
        self.ip = {h: "10.232.%d.%d" % (self.net, i + 1) for i, h in enumerate(self.names)}
        self.switch = "%s_switch" % self.tag
        self.netem = {}  # host -> Popen of its palpate_netem

    def up(self):
        sh("ip", "netns", "add", self.switch)
        sh("ip", "-n", self.switch, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
        sh("ip", "-n", self.switch, "link", "set", "br0", "up")
        for h in self.names:
            ns = self.ns[h]
            sh("ip", "netns", "add", ns)
            sh("ip", "-n", ns, "link", "set", "lo", "up")
            sh("ip", "link", "add", "eth0", "netns", ns, "type", "veth", "peer", "name", h[:15], "netns", self.switch)
            sh("ip", "-n", self.switch, "link", "set", h[:15], "master", "br0", "up")
            sh("ip", "-n", ns, "addr", "add", self.ip[h] + "/24", "dev", "eth0")
            sh("ip", "-n", ns, "link", "set", "eth0", "up", "multicast", "on")
            sh("ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0")  # DDS discovery multicast
        return self

    def down(self):
        self.clear()
        for ns in list(self.ns.values()) + [self.switch]:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)

    def cmd(self, host, argv):
        return ["ip", "netns", "exec", self.ns[host]] + list(argv)

    def impair(self, netem, loss_pct=0, delay_ms=0, jitter_ms=0, duplicate_pct=0, reorder_pct=0, reorder_ms=3):
        """Applies one impairment to every host's link (replacing any before)."""
        self.clear()
        for h in self.names:
            ns = self.ns[h]
            if loss_pct:
                rules = ("table ip palpate_impair {\n  chain wire_in {\n"
                         "    type filter hook prerouting priority -450;\n"
                         '    iifname "eth0" ip saddr != %s numgen random mod 100 < %d drop\n  }\n}\n'
                         % (self.ip[h], int(loss_pct)))
                subprocess.run(["ip", "netns", "exec", ns, "nft", "-f", "-"], input=rules, text=True, check=True,
                               capture_output=True)
            if delay_ms or duplicate_pct or reorder_pct:
                args = [netem, "--queue", "0", "--delay-ms", str(delay_ms), "--jitter-ms", str(jitter_ms),
                        "--duplicate-pct", str(duplicate_pct), "--reorder-pct", str(reorder_pct),
                        "--reorder-ms", str(reorder_ms), "--mark", str(NETEM_MARK), "--seed", str(len(self.netem) + 1)]
                p = subprocess.Popen(self.cmd(h, args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                # Its queue bound before the rule sends it packets (--queue-bypass would let them
                # through unimpaired while no program listens, never drop them).
                line = p.stderr.readline()
                if "ready" not in line:
                    raise RuntimeError("palpate_netem on %s: %s%s" % (h, line, p.stderr.read()))
                self.netem[h] = p
                sh(*self.cmd(h, ["iptables", "-t", "mangle", "-A", "PREROUTING", "-i", "eth0", "!", "-s", self.ip[h],
                                 "-p", "udp", "-m", "mark", "!", "--mark", str(NETEM_MARK), "-j", "NFQUEUE",
                                 "--queue-num", "0", "--queue-bypass"]))

    def clear(self):
        """Removes every impairment: the rules first, then the delayers (which let go of what
        they hold as they stop). Returns the delayers' counts."""
        counts = {}
        for h in self.names:
            ns = self.ns[h]
            subprocess.run(["ip", "netns", "exec", ns, "nft", "delete", "table", "ip", "palpate_impair"],
                           capture_output=True)
            subprocess.run(["ip", "netns", "exec", ns, "iptables", "-t", "mangle", "-F", "PREROUTING"], capture_output=True)
        for h, p in self.netem.items():
            p.send_signal(signal.SIGINT)
            out, _ = p.communicate(timeout=10)
            try:
                counts[h] = json.loads(out.strip().splitlines()[-1])
            except (ValueError, IndexError):
                counts[h] = {"error": out}
        self.netem = {}
        return counts


class Deployment:
    """The closed loop on Hosts (layout three or one), and an observer palpate_monitor on the
    console host recording into <tmp>/observer."""

    def __init__(self, hosts, container, monitor, domain, tmp, layout="three",
                 scenario="config/scenarios/press_and_hold.yaml", view_port=8765, observe_s=600, qos=None,
                 input_deadline_s=None):
        self.hosts, self.domain, self.tmp, self.procs = hosts, domain, tmp, []
        self.env = dict(os.environ, PALPATE_DOMAIN_ID=str(domain), PALPATE_TRANSPORT="network")
        self.obs_dir = os.path.join(tmp, "observer")
        placement = dict(PROCESSES) if layout == "three" else {
            "console": PROCESSES["console"] + "," + PROCESSES["patient"], "monitor": "view"}
        for host, names in placement.items():
            graph = os.path.join(tmp, host + ".yaml")
            subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--sensed",
                            "--domain", str(domain), "--scenario", scenario, "--view", str(view_port),
                            "--processes", names, "--out", graph]
                           + (["--qos", ",".join("%s=%s" % kv for kv in qos.items())] if qos else [])
                           + (["--input-deadline", str(input_deadline_s)] if input_deadline_s else []), check=True)
            self.start(host, [os.path.join(ROOT, "bringup", "launch"), graph, "--container", container], host + ".log")
        self.start("console", [monitor, "--out", self.obs_dir, "--quiet", "--duration", str(observe_s)],
                   "observer.log")

    def start(self, host, argv, log_name):
        log = open(os.path.join(self.tmp, log_name), "w")
        p = subprocess.Popen(self.hosts.cmd(host, argv), stdout=log, stderr=subprocess.STDOUT, env=self.env,
                             start_new_session=True)
        self.procs.append((p, log))
        return p

    def log(self, name, tail=3000):
        try:
            with open(os.path.join(self.tmp, name)) as f:
                return f.read()[-tail:]
        except FileNotFoundError:
            return ""

    def stop(self):
        for p, log in reversed(self.procs):
            stop_group(p)
            log.close()
        self.procs = []


class Presses:
    """Follows the observer's handle.csv as it grows: a press is the handle below
    `below_m` (halfway down press_and_hold.yaml's 45 mm stroke), whatever the force does, so
    that a case that fades the force still counts its press. `started`/`ended` count them;
    `spans` are the (down, up) receive times of the crossings."""

    def __init__(self, path, below_m=-0.075):
        self.path, self.offset, self.header, self.below_m = path, 0, True, below_m
        self.started, self.ended, self.spans = 0, 0, []
        self.down, self.t_start = False, None

    def poll(self):
        try:
            with open(self.path) as f:
                f.seek(self.offset)
                chunk = f.read()
        except FileNotFoundError:
            return
        lines = chunk.split("\n")
        self.offset += len(chunk) - len(lines[-1])
        for line in lines[:-1]:
            if self.header:
                self.header = False
                continue
            cols = line.split(",")
            if len(cols) < 5:
                continue
            t, z = float(cols[0]), float(cols[4])
            if z < self.below_m and not self.down:
                self.down, self.t_start = True, t
                self.started += 1
            elif z > self.below_m + 0.005 and self.down:  # 5 mm of hysteresis
                self.down = False
                self.ended += 1
                self.spans.append((self.t_start, t))

    def wait(self, pred, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.poll()
            if pred(self):
                return True
            time.sleep(0.02)
        return False


def press_figures(obs_dir, t0, t1):
    """Figures of the press whose handle span (Presses) is [t0, t1] (observer receive times)."""
    wrench = [(float(w["t_rx_s"]), force(w)) for w in read_csv(os.path.join(obs_dir, "wrench.csv"))]
    handle = [(float(h["t_rx_s"]), float(h["z"])) for h in read_csv(os.path.join(obs_dir, "handle.csv"))]
    contact = read_csv(os.path.join(obs_dir, "contact.csv"))
    status = read_csv(os.path.join(obs_dir, "status.csv"))
    F = [f for t, f in wrench if t0 - 0.5 <= t <= t1 + 0.5]
    r = {"t0": t0, "t1": t1, "non_finite": sum(1 for f in F if not math.isfinite(f)),
         "max_force_N": max(F, default=float("nan")), "peak_force_N": max(F, default=float("nan"))}
    # The hold: the hand has stopped HOLD_FROM_S after it passed halfway down and leaves about
    # HOLD_TO_S after it (press_and_hold.yaml; the operator model lags its path). Two 1.5 s
    # windows in it, early and late.

    def pp(a, b):
        z = [v for t, v in handle if a <= t <= b]
        return (max(z) - min(z)) * 1e3 if len(z) > 10 else float("nan")
    r["hold_pp_early_mm"] = pp(t0 + HOLD_FROM_S, t0 + HOLD_FROM_S + 1.5)
    r["hold_pp_late_mm"] = pp(t0 + HOLD_TO_S - 1.5, t0 + HOLD_TO_S)
    rows = [c for c in contact if t0 + HOLD_FROM_S <= float(c["t_rx_s"]) <= t0 + HOLD_TO_S]
    r["contact_rate_hz"] = len(rows) / (HOLD_TO_S - HOLD_FROM_S)
    r["max_penetration_mm"] = max((float(c["depth"]) * 1e3 for c in rows), default=float("nan"))
    windows = [s for s in status if s["name"] == "mtm_control" and t0 + 1.0 <= float(s["t_rx_s"]) <= t1
               and float(s["latency_median_s"]) > 0]
    r["latency_median_ms"] = sorted(float(s["latency_median_s"]) for s in windows)[len(windows) // 2] * 1e3 \
        if windows else float("nan")
    r["latency_p99_ms"] = sorted(float(s["latency_p99_s"]) for s in windows)[len(windows) // 2] * 1e3 \
        if windows else float("nan")
    return r


def all_rows_bounded(obs_dir, bound_N=8.0):
    """(max |F|, count of non-finite) over every command the observer saw."""
    F = [force(w) for w in read_csv(os.path.join(obs_dir, "wrench.csv"))]
    return max(F, default=float("nan")), sum(1 for f in F if not math.isfinite(f))


def run_cases(hosts, dep, netem, cases, log=print, press_timeout_s=40):
    """Press 1 clean (the reference); then per case: the case during one press (applied in the
    rest before it, removed when it ends), the next press clean. Returns [{case, span, after,
    netem}] with the reference first as case 'clean'; spans are (start, end) receive times, for
    press_figures once the observer has flushed its rows (after Deployment.stop)."""
    p = Presses(os.path.join(dep.obs_dir, "handle.csv"))
    if not p.wait(lambda s: s.ended >= 1, 90):
        raise RuntimeError("no first press within 90 s\n" + dep.log("console.log") + dep.log("patient.log"))
    out = [{"case": "clean", "span": p.spans[0]}]
    for case in cases:
        n = p.ended
        hosts.impair(netem, **CASES[case])
        ok = p.wait(lambda s: s.ended >= n + 1, press_timeout_s)
        r = {"case": case, "netem": hosts.clear()}
        if not ok:
            r["error"] = "no press ended within %d s under %s" % (press_timeout_s, case)
        else:
            r["span"] = p.spans[n]
            if p.wait(lambda s: s.ended >= n + 2, press_timeout_s):
                r["after"] = p.spans[n + 1]
            else:
                r["error"] = "no press after %s" % case
        log(json.dumps(r))
        out.append(r)
    return out


def case_figures(obs_dir, runs):
    """press_figures of each run_cases entry: 'impaired' (its press) and 'after' (the next)."""
    for r in runs:
        if "span" in r:
            r["impaired"] = press_figures(obs_dir, *r["span"])
        if "after" in r:
            r["after_figures"] = press_figures(obs_dir, *r["after"])
    return runs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--container", required=True)
    ap.add_argument("--monitor", required=True)
    ap.add_argument("--netem", default=os.path.join(ROOT, "install", "palpate", "lib", "palpate", "palpate_netem"))
    ap.add_argument("--layout", default="three", choices=["three", "one"])
    ap.add_argument("--scenario", default="config/scenarios/press_and_hold.yaml")
    ap.add_argument("--cases", default="", help="impairment cases, comma-separated: " + ", ".join(CASES))
    ap.add_argument("--presses", type=int, default=3, help="without --cases: clean presses to measure")
    ap.add_argument("--loop-qos", default="loop", choices=["loop", "reliable"],
                    help="the loop topics that cross hosts: the shipped best-effort newest-sample 'loop' "
                         "profile, or reliable (keep last 1) on both ends, to compare")
    ap.add_argument("--input-deadline", type=float, default=None, metavar="S",
                    help="mtm_control's input_deadline_s (default 0.02: a 10 ms link fades the force out)")
    ap.add_argument("--domain", type=int, default=220)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    cases = [c for c in a.cases.split(",") if c]
    for c in cases:
        if c not in CASES:
            sys.exit("hosts.py: unknown case '%s' (expected one of %s)" % (c, ", ".join(CASES)))
    tmp = tempfile.mkdtemp(prefix="palpate_hosts_")
    hosts = Hosts().up()
    dep = None
    try:
        qos = {t: "loop_reliable" for t in LOOP_TOPICS} if a.loop_qos == "reliable" else None
        dep = Deployment(hosts, a.container, a.monitor, a.domain, tmp, a.layout, a.scenario, qos=qos,
                         input_deadline_s=a.input_deadline)
        if cases:
            runs = run_cases(hosts, dep, a.netem, cases)
            dep.stop()
            results = case_figures(dep.obs_dir, runs)
        else:
            p = Presses(os.path.join(dep.obs_dir, "handle.csv"))
            if not p.wait(lambda s: s.ended >= a.presses, 60 + 15 * a.presses):
                sys.exit("hosts.py: fewer than %d presses\n%s" % (a.presses, dep.log("console.log")))
            dep.stop()
            results = [dict(press_figures(dep.obs_dir, *span), case="clean", layout=a.layout) for span in p.spans]
        for r in results:
            print(json.dumps(r), flush=True)
        with open(os.path.join(dep.obs_dir, "summary.txt")) as f:
            print(f.read())
        if a.json:
            with open(a.json, "w") as f:
                json.dump(results, f, indent=1)
    finally:
        if dep:
            dep.stop()
        hosts.down()
    print("run folder:", tmp)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Remote monitoring: the closed loop runs on one "host" and is watched from another, over a
real (virtual) network — two network namespaces this test makes, joined by a veth pair, with
PALPATE_TRANSPORT=network on both sides (multicast discovery on the veth; no loopback shortcut,
nothing on the machine's own interfaces). From the second host:

- `palpate topic list` (Cyclone DDS) sees the loop's topics;
- `palpate bag record` (Fast DDS) records /palpate/contact at > 500 Hz;
- the live view (palpate::View, its own graph) advertises the loop's topics to a Foxglove
  client on that host's loopback, which decodes /palpate/contact from the advertised schema.

usage: test_remote_monitoring.py CONTAINER PALPATE CHECKERS_DIR
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTAINER = PALPATE = CHECKERS = None
DOMAIN = 88
TAG = "p%d" % (os.getpid() % 100000)
HOSTS = {"loop": ("%s_loop" % TAG, "10.231.%d.1" % (os.getpid() % 200)),
         "watch": ("%s_watch" % TAG, "10.231.%d.2" % (os.getpid() % 200))}


def sh(*cmd, **kw):
    return subprocess.run(list(cmd), check=True, capture_output=True, text=True, **kw)


def in_ns(host, cmd):
    return ["ip", "netns", "exec", HOSTS[host][0]] + cmd


class RemoteMonitoring(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="palpate_remote_")
        cls.procs = []
        a, b = HOSTS["loop"][0], HOSTS["watch"][0]
        for ns in (a, b):
            sh("ip", "netns", "add", ns)
            sh("ip", "-n", ns, "link", "set", "lo", "up")
        sh("ip", "link", "add", "ve_" + TAG + "a", "netns", a, "type", "veth", "peer", "name", "ve_" + TAG + "b",
           "netns", b)
        for host, side in (("loop", "a"), ("watch", "b")):
            ns, ip = HOSTS[host]
            dev = "ve_" + TAG + side
            sh("ip", "-n", ns, "addr", "add", ip + "/24", "dev", dev)
            sh("ip", "-n", ns, "link", "set", dev, "up", "multicast", "on")
            sh("ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)  # DDS discovery multicast
        cls.env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN), PALPATE_TRANSPORT="network")
        graph = os.path.join(cls.tmp, "loop.yaml")
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--domain", str(DOMAIN),
                        "--out", graph], check=True)
        cls.start("loop", [os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER], "loop.log")
        cls.view_port = 8765
        view = os.path.join(cls.tmp, "view.yaml")
        with open(view, "w") as f:
            f.write("domain: %d\nprocesses:\n  - name: view\n    backend: fastdds\n    components:\n"
                    "      - type: palpate::View\n        name: view\n        parameters: {port: %d}\n"
                    % (DOMAIN, cls.view_port))
        cls.start("watch", [os.path.join(ROOT, "bringup", "launch"), view, "--container", CONTAINER], "view.log")

    @classmethod
    def start(cls, host, cmd, log_name):
        log = open(os.path.join(cls.tmp, log_name), "w")
        cls.procs.append((subprocess.Popen(in_ns(host, cmd), stdout=log, stderr=subprocess.STDOUT, env=cls.env), log))

    @classmethod
    def tearDownClass(cls):
        for p, log in reversed(cls.procs):
            if p.poll() is None:
                p.send_signal(2)
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    p.kill()
            log.close()
        for host in HOSTS.values():
            subprocess.run(["ip", "netns", "del", host[0]], capture_output=True)
        if not os.environ.get("PALPATE_KEEP_TMP"):
            shutil.rmtree(cls.tmp, ignore_errors=True)

    def log(self, name):
        with open(os.path.join(self.tmp, name)) as f:
            return f.read()[-3000:]

    def test_1_topic_list_from_the_other_host(self):
        deadline = time.time() + 30
        out = ""
        while time.time() < deadline:
            r = subprocess.run(in_ns("watch", [PALPATE, "topic", "list", "--backend", "cyclonedds"]), env=self.env,
                               capture_output=True, text=True, timeout=60)
            out = r.stdout
            if "/palpate/contact" in out and "/MTMR/measured_js" in out:
                break
            time.sleep(1)
        self.assertIn("/palpate/contact", out, self.log("loop.log"))
        self.assertIn("/PSM1/measured_cp", out)

    def test_2_record_from_the_other_host(self):
        out_dir = os.path.join(self.tmp, "bag")
        r = subprocess.run(in_ns("watch", [PALPATE, "--backend", "fastdds", "bag", "record", "/palpate/contact",
                                           "-o", out_dir, "--duration", "8"]),
                           env=self.env, capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        info = subprocess.run([PALPATE, "bag", "info", out_dir], capture_output=True, text=True, timeout=30)
        line = [l for l in info.stdout.splitlines() if "/palpate/contact" in l]
        self.assertTrue(line, info.stdout)
        count = int(line[0].split("Count:")[1].split("|")[0]) if "Count:" in line[0] else None
        self.assertIsNotNone(count, info.stdout)
        # The loop's ~1 kHz over a network hop, for as long as the recorder had its writer
        # (discovery across the hop takes a few seconds on a loaded machine).
        duration_s = float(info.stdout.split("Duration:")[1].split("s")[0])
        self.assertGreater(duration_s, 2.0, info.stdout)
        self.assertGreater(count / duration_s, 500, info.stdout)

    def test_3_view_on_the_other_host(self):
        r = subprocess.run(in_ns("watch", ["node", os.path.join(CHECKERS, "view_live_check.mjs"),
                                           "ws://127.0.0.1:%d" % self.view_port, "--topics", "/palpate/contact",
                                           "--messages", "50", "--timeout", "40"]),
                           env=self.env, capture_output=True, text=True, timeout=60)
        lines = [l for l in r.stdout.splitlines() if l.startswith("{")]
        self.assertTrue(lines, r.stdout + r.stderr + self.log("view.log"))
        res = json.loads(lines[-1])
        self.assertTrue(res["ok"], res.get("why", "") + self.log("view.log"))
        self.assertAlmostEqual(res["topics"]["/palpate/contact"]["last"]["spr_radius"], 0.015)


if __name__ == "__main__":
    CONTAINER, PALPATE, CHECKERS = sys.argv[1:4]
    unittest.main(argv=sys.argv[:1], verbosity=2)

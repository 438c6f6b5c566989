#!/usr/bin/python3
"""The closed loop across three hosts (issue 11), each a network namespace this test makes,
joined by a bridge in another (tools/hosts.py): console (mtm_sim, mtm_control, teleop),
patient side (psm_sim, collision, perception, camera), monitor (the live view; the recorder and
`palpate topic` run there too). Both vendors on both sides of every hop; PALPATE_TRANSPORT=network,
multicast discovery on the namespaces' own eth0. Nothing on the machine's interfaces.

- From the monitor host: `palpate topic list` (Cyclone DDS) lists every topic of the loop;
  `palpate bag record` (Fast DDS) records /palpate/contact at > 500 Hz; a Foxglove client on
  that host's loopback decodes /palpate/contact through the view.
- Across the hosts, clean: the loop closes (contact at the console > 500 Hz in a press, a
  press's peak force over 1.5 N). The figures beside one host's: tools/hosts.py, docs/network.md.
- Impaired links, one press each (tools/hosts.py's cases: 1/5/20 % loss, 2 ± 1 and 10 ± 3 ms
  delay, 10 % duplication, 10 % reordering), the press after it clean: the delayers really
  held and copied packets; the force commanded to the MTM stays finite and within
  mtm_control's 8 N bound in every command of the run; after each case the loop carries on
  (contacts at the console in the next press's hold at least 60 % of the clean press's rate),
  and after the last one it is back (80 %).
  The hold's handle motion early and late under each case is printed and goes into
  docs/network.md; it is not asserted: under 2 ± 1 ms jitter it has grown (an open problem,
  docs/network.md), and a test may not claim what the loop does not do.

usage: test_hosts.py CONTAINER PALPATE MONITOR NETEM CHECKERS_DIR
"""
import json
import os
import subprocess
import sys
import tempfile
import shutil
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import hosts as hosts_tool  # noqa: E402

CONTAINER = PALPATE = MONITOR = NETEM = CHECKERS = None
DOMAIN = 89
VIEW_PORT = 8765
FORCE_BOUND_N = 8.0


class ThreeHosts(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="palpate_hosts_test_")
        cls.hosts = hosts_tool.Hosts().up()
        cls.dep = hosts_tool.Deployment(cls.hosts, CONTAINER, MONITOR, DOMAIN, cls.tmp, "three",
                                        view_port=VIEW_PORT)
        cls.env = cls.dep.env

    @classmethod
    def tearDownClass(cls):
        cls.dep.stop()
        cls.hosts.down()
        if not os.environ.get("PALPATE_KEEP_TMP"):
            shutil.rmtree(cls.tmp, ignore_errors=True)

    def on_monitor(self, argv, timeout):
        return subprocess.run(self.hosts.cmd("monitor", argv), env=self.env, capture_output=True, text=True,
                              timeout=timeout)

    def test_1_every_topic_listed_on_the_monitor_host(self):
        wanted = {"/MTMR/measured_js", "/MTMR/measured_cp", "/MTMR/servo_jf", "/PSM1/servo_cp", "/PSM1/measured_cp",
                  "/PSM1/measured_cv", "/palpate/contact", "/palpate/haptic_wrench", "/palpate/scene",
                  "/palpate/scene_mesh", "/camera/depth/points", "/palpate/status"}
        deadline, seen = time.time() + 40, set()
        while time.time() < deadline and not wanted <= seen:
            r = self.on_monitor([PALPATE, "topic", "list", "--backend", "cyclonedds"], 60)
            seen = {line.split()[0] for line in r.stdout.splitlines() if line.startswith("/")}
            time.sleep(1)
        self.assertEqual(wanted - seen, set(), "not listed on the monitor host\n" + self.dep.log("console.log"))

    def test_2_record_on_the_monitor_host(self):
        out_dir = os.path.join(self.tmp, "bag")
        r = self.on_monitor([PALPATE, "--backend", "fastdds", "bag", "record", "/palpate/contact", "-o", out_dir,
                             "--duration", "6"], 60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        info = subprocess.run([PALPATE, "bag", "info", out_dir], capture_output=True, text=True, timeout=30)
        line = [l for l in info.stdout.splitlines() if "/palpate/contact" in l]
        self.assertTrue(line and "Count:" in line[0], info.stdout)
        count = int(line[0].split("Count:")[1].split("|")[0])
        duration_s = float(info.stdout.split("Duration:")[1].split("s")[0])
        self.assertGreater(duration_s, 2.0, info.stdout)
        self.assertGreater(count / duration_s, 500, info.stdout)

    def test_3_view_on_the_monitor_host(self):
        r = self.on_monitor(["node", os.path.join(CHECKERS, "view_live_check.mjs"), "ws://127.0.0.1:%d" % VIEW_PORT,
                             "--topics", "/palpate/contact", "--messages", "50", "--timeout", "40"], 60)
        lines = [l for l in r.stdout.splitlines() if l.startswith("{")]
        self.assertTrue(lines, r.stdout + r.stderr + self.dep.log("monitor.log"))
        res = json.loads(lines[-1])
        self.assertTrue(res["ok"], res.get("why", "") + self.dep.log("monitor.log"))
        self.assertAlmostEqual(res["topics"]["/palpate/contact"]["last"]["spr_radius"], 0.015)

    def test_4_impaired_links(self):
        runs = hosts_tool.run_cases(self.hosts, self.dep, NETEM, list(hosts_tool.CASES),
                                    log=lambda line: print(line, flush=True))
        self.dep.stop()
        runs = hosts_tool.case_figures(self.dep.obs_dir, runs)
        for r in runs:
            print(json.dumps(r), flush=True)
        max_F, non_finite = hosts_tool.all_rows_bounded(self.dep.obs_dir)
        self.assertEqual(non_finite, 0)
        self.assertLessEqual(max_F, FORCE_BOUND_N + 1e-9)
        clean = runs[0]["impaired"]
        self.assertGreater(clean["contact_rate_hz"], 500, clean)
        self.assertGreater(clean["peak_force_N"], 1.5, clean)
        for r in runs[1:]:
            with self.subTest(case=r["case"]):
                self.assertNotIn("error", r, r)
                after = r["after_figures"]
                # The delayers really held and copied what they were asked to.
                counts = r["netem"]
                if r["case"] in ("delay2", "delay10", "dup", "reorder"):
                    self.assertTrue(counts and all(c.get("packets", 0) > 100 for c in counts.values()), counts)
                if r["case"] == "dup":
                    self.assertTrue(all(c["duplicated"] > 10 for c in counts.values()), counts)
                if r["case"] == "reorder":
                    self.assertTrue(all(c["reordered"] > 10 for c in counts.values()), counts)
                self.assertGreater(after["contact_rate_hz"], 0.6 * clean["contact_rate_hz"], after)
        # Back after the last case: the loop's throughput as before. (Not its peak force: some
        # presses across hosts peak at 4.5-5 N against the usual 3 N, clean ones too — an open
        # problem, docs/network.md.)
        last = runs[-1]["after_figures"]
        self.assertGreater(last["contact_rate_hz"], 0.8 * clean["contact_rate_hz"], last)


if __name__ == "__main__":
    CONTAINER, PALPATE, MONITOR, NETEM, CHECKERS = sys.argv[1:6]
    unittest.main(argv=sys.argv[:1], verbosity=2)

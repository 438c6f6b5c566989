#!/usr/bin/python3
"""The live view during a closed-loop run (mixed vendors, one process per component, the view
in its own process), checked by independent clients:

- Foxglove's own WebSocket client (tests/checkers/view_live_check.mjs) sees serverInfo and
  channels for the loop's topics from both vendors' processes, with ros2msg schemas it parses
  itself; it decodes the CDR of /palpate/contact, /MTMR/measured_js, the view's markers and
  /tf, and the page's JSON state;
- channels appear and go with their writers (another process on the other vendor);
- headless Chromium (tests/checkers/view_page_check.mjs) loads the page: the canvas is not
  blank, it has the scene's meshes, and during a press two screenshots a second apart differ
  where the force arrow is.

usage: test_view_live.py CONTAINER CHECKERS_DIR
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTAINER = CHECKERS = None
DOMAIN = 81


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def node(script, *args, timeout):
    p = subprocess.run(["node", os.path.join(CHECKERS, script), *args], capture_output=True, text=True,
                       timeout=timeout)
    lines = [l for l in p.stdout.splitlines() if l.startswith("{")]
    if not lines:
        raise AssertionError("%s printed no result (rc %d): %s %s" % (script, p.returncode, p.stdout[-2000:], p.stderr[-2000:]))
    return p.returncode, json.loads(lines[-1])


class LiveView(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="palpate_view_")
        cls.port = free_port()
        graph = os.path.join(cls.tmp, "graph.yaml")
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--view",
                        str(cls.port), "--domain", str(DOMAIN), "--out", graph], check=True)
        cls.log = open(os.path.join(cls.tmp, "launch.log"), "w")
        env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN))
        cls.launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER],
                                        stdout=cls.log, stderr=subprocess.STDOUT, env=env)
        deadline = time.time() + 30
        while time.time() < deadline:
            try:
                socket.create_connection(("127.0.0.1", cls.port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.2)

    @classmethod
    def tearDownClass(cls):
        if cls.launcher.poll() is None:
            cls.launcher.send_signal(2)
            cls.launcher.wait(timeout=30)
        cls.log.close()
        if not os.environ.get("PALPATE_KEEP_TMP"): shutil.rmtree(cls.tmp, ignore_errors=True)

    def launch_log(self):
        self.log.flush()
        with open(os.path.join(self.tmp, "launch.log")) as f:
            return f.read()[-4000:]

    def test_2_a_foxglove_client_sees_and_decodes_the_graph(self):
        topics = ["/palpate/contact", "/MTMR/measured_js", "/palpate/view/markers", "/tf", "/palpate/view/state"]
        first = subprocess.Popen(["node", os.path.join(CHECKERS, "view_live_check.mjs"), "ws://127.0.0.1:%d" % self.port,
                                  "--topics", ",".join(topics), "--messages", "150", "--once",
                                  "/palpate/view/scene_markers", "--timeout", "40"], stdout=subprocess.PIPE, text=True)
        # A second client, subscribing while the first holds the view's scene reader open
        # (no new DDS reader, so no transient-local replay), still gets the scene markers at
        # once: the channel is latched. And the full Scene, through a reader of its own.
        time.sleep(3)
        rc, r2 = node("view_live_check.mjs", "ws://127.0.0.1:%d" % self.port, "--once",
                      "/palpate/view/scene_markers,/palpate/scene", "--timeout", "10", timeout=30)
        self.assertEqual(rc, 0, r2.get("why"))
        self.assertEqual(len(r2["topics"]["/palpate/scene"]["last"]["meshes"]), 2)
        self.assertEqual(len(r2["topics"]["/palpate/view/scene_markers"]["last"]["markers"]), 3)
        out, _ = first.communicate(timeout=60)
        lines = [l for l in out.splitlines() if l.startswith("{")]
        self.assertTrue(lines, out[-2000:])
        r = json.loads(lines[-1])
        self.assertEqual(first.returncode, 0, "%s\n%s" % (r.get("why"), self.launch_log()))
        self.assertIn("palpate", r["server"]["name"])
        ch = r["channels"]
        # Topics of processes on both vendors (mtm_sim: Fast DDS; mtm_control: Cyclone DDS).
        for topic, schema in [("/palpate/contact", "palpate_msgs/msg/ContactState"),
                              ("/MTMR/measured_js", "sensor_msgs/msg/JointState"),
                              ("/palpate/haptic_wrench", "geometry_msgs/msg/WrenchStamped"),
                              ("/palpate/view/markers", "visualization_msgs/msg/MarkerArray"),
                              ("/tf", "tf2_msgs/msg/TFMessage")]:
            self.assertIn(topic, ch)
            self.assertEqual(ch[topic]["schemaName"], schema)
            self.assertEqual((ch[topic]["encoding"], ch[topic]["schemaEncoding"]), ("cdr", "ros2msg"))
        contact = r["topics"]["/palpate/contact"]["last"]
        self.assertAlmostEqual(contact["spr_radius"], 0.015)
        self.assertEqual(contact["header"]["frame_id"], "PSM1_base")
        js = r["topics"]["/MTMR/measured_js"]["last"]
        self.assertEqual(len(js["position"]), 7)
        markers = r["topics"]["/palpate/view/markers"]["last"]["markers"]
        self.assertEqual([m["ns"] for m in markers], ["contact"] * 5)
        self.assertEqual(markers[4]["type"], 0)  # the force arrow
        # The tip marker sits where the contact says the tip is (both decoded independently).
        tip = markers[0]["pose"]["position"]
        self.assertLess(abs(tip["z"] - contact["tool_tip"]["z"]), 0.02)
        frames = {(t["header"]["frame_id"], t["child_frame_id"]) for t in r["topics"]["/tf"]["last"]["transforms"]}
        self.assertLessEqual({("world", "PSM1_base"), ("PSM1_base", "PSM1_tip"), ("world", "MTMR_base"),
                              ("MTMR_base", "MTMR_handle")}, frames)
        scene = r["topics"]["/palpate/view/scene_markers"]["last"]["markers"]
        self.assertEqual([m["type"] for m in scene], [11, 11, 11])  # DELETEALL entry + two TRIANGLE_LISTs
        self.assertEqual(scene[0]["action"], 3)
        self.assertEqual(sorted(m["text"] for m in scene[1:]), ["organ", "rib"])
        state = r["topics"]["/palpate/view/state"]["last"]
        names = {s["name"] for s in state["statuses"]}
        self.assertLessEqual({"mtm_sim", "mtm_control", "teleop", "psm_sim", "collision", "view"}, names)

    def test_1_the_page_in_a_browser_shows_the_force_arrow_moving(self):
        rc, r = node("view_page_check.mjs", "http://127.0.0.1:%d/" % self.port, "--out", self.tmp,
                     "--force", "0.5", "--meshes", "2", "--timeout", "60", timeout=80)
        self.assertEqual(rc, 0, "%s\n%s" % (r.get("why"), json.dumps(r)[:3000]))
        self.assertGreater(r["first"]["lit_fraction"], 0.05)
        self.assertTrue(r["arrow_box_differs"])
        out = os.environ.get("PALPATE_VIEW_SCREENSHOT_DIR")
        if out:  # docs/ gets its screenshot from a run of this test
            shutil.copy(os.path.join(self.tmp, "view_a.png"), os.path.join(out, "view.png"))

    def test_3_channels_come_and_go_with_their_writers(self):
        client = subprocess.Popen(["node", os.path.join(CHECKERS, "view_live_check.mjs"), "ws://127.0.0.1:%d" % self.port,
                                   "--watch", "/extra/joint_states", "--timeout", "60"], stdout=subprocess.PIPE, text=True)
        graph = os.path.join(self.tmp, "extra.yaml")
        with open(graph, "w") as f:  # a writer on the other vendor from the view's, in a process of its own
            f.write("domain: %d\nprocesses:\n  - name: extra\n    backend: fastdds\n    components:\n"
                    "      - type: palpate::JointStateSource\n        name: extra\n        parameters: {rate_hz: 100}\n"
                    "        remap: {joint_states: /extra/joint_states}\n" % DOMAIN)
        writer = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        try:
            self.assertEqual(client.stdout.readline().strip(), "advertised /extra/joint_states")
            t_stop = time.time()
            writer.send_signal(2)
            writer.wait(timeout=30)
            self.assertEqual(client.stdout.readline().strip(), "unadvertised /extra/joint_states")
            self.assertLess(time.time() - t_stop, 15)
            self.assertEqual(client.wait(timeout=10), 0)
        finally:
            for p in (writer, client):
                if p.poll() is None:
                    p.kill()
            client.stdout.close()


if __name__ == "__main__":
    CONTAINER, CHECKERS = sys.argv[1], sys.argv[2]
    unittest.main(argv=sys.argv[:1], verbosity=2)

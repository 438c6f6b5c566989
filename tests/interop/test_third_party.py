#!/usr/bin/python3
"""Raw-Cyclone peers built from the IDL alone (idlc C types, no palpate code) talk to
palpate components on both vendors: palpate → raw peer → palpate, fields intact; and a
third-party depth-sensor driver feeds palpate's perception, which meshes its cloud.

usage: test_third_party.py CONTAINER CLI RAW_PEER RAW_CLOUD_DRIVER
"""
import os
import re
import subprocess
import sys
import tempfile
import unittest

CONTAINER = CLI = PEER = CLOUD = None
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bringup"))
from palpate_launch import graph as launch_graph  # noqa: E402  (the graph schema and the container's spec)
LOOPBACK = ("<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
            "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
            "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>"
            "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>")


class ThirdParty(unittest.TestCase):
    def start_component(self, component, backend, domain):
        """One palpate component (a YAML flow mapping) in its own container process on the
        test's domain and loopback; returns the process and the environment for its peers."""
        tmp = tempfile.TemporaryDirectory(prefix="palpate-third-party-")
        self.addCleanup(tmp.cleanup)
        graph = os.path.join(tmp.name, "graph.yaml")
        with open(graph, "w") as f:
            f.write(f"processes:\n  - name: p\n    components:\n      - {component}\n")
        spec = launch_graph.write_spec(launch_graph.load_graph(graph), "p", tmp.name)
        env = dict(os.environ, PALPATE_DOMAIN_ID=str(domain), CYCLONEDDS_URI=LOOPBACK)
        proc = subprocess.Popen([CONTAINER, "--spec", spec, "--backend", backend, "--domain", str(domain)],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        return proc, env

    def run_graph(self, backend, domain):
        prefix = f"/tp{os.getpid()}_{domain}"
        src, env = self.start_component(f"{{type: palpate::JointStateSource, name: src, parameters: {{rate_hz: 200, "
                                        f"joints: 3}}, remap: {{joint_states: {prefix}/in}}}}", backend, domain)
        peer = subprocess.Popen([PEER, str(domain), prefix, "12"], stdout=subprocess.PIPE, text=True, env=env)
        try:
            echo = subprocess.run([CLI, "topic", "echo", prefix + "/out", "-n", "3", "--backend", backend,
                                   "--duration", "11", "--wait", "10"],
                                  capture_output=True, text=True, timeout=60, env=env)
            out, _ = peer.communicate(timeout=60)
        finally:
            src.terminate()
            src.communicate(timeout=30)
            peer.kill()
        self.assertEqual(peer.returncode, 0, out)
        self.assertIn('name: ["joint_1", "joint_2", "joint_3"]', echo.stdout, echo.stdout + echo.stderr)
        self.assertIn('frame_id: "MTMR_base"', echo.stdout)
        positions = re.findall(r"^position: \[(.*)\]$", echo.stdout, re.M)
        self.assertTrue(positions, echo.stdout)
        for line in positions:
            values = [float(v) for v in line.split(",")]
            self.assertEqual(len(values), 3)
            for v in values:  # amplitude 0.5 rad, +1000 added by the raw peer
                self.assertTrue(999.4 <= v <= 1000.6, line)

    def run_perception(self, backend, domain):
        prefix = f"/tpc{os.getpid()}_{domain}"
        proc, env = self.start_component(f"{{type: palpate::Perception, name: perception, "
                                         f"remap: {{cloud: {prefix}/points, scene_mesh: {prefix}/scene_mesh}}}}",
                                         backend, domain)
        try:
            driver = subprocess.run([CLOUD, str(domain), prefix, "6"], capture_output=True, text=True, timeout=60,
                                    env=env)
        finally:
            proc.terminate()
            log, _ = proc.communicate(timeout=30)
        self.assertEqual(driver.returncode, 0, driver.stdout + driver.stderr + log)
        m = re.search(r"mesh: (\d+) triangles, (\d+) vertices, max plane error ([\d.]+) mm, frame (\S+), "
                      r"stamp_ok (\d)", driver.stdout)
        self.assertTrue(m, driver.stdout)
        triangles, vertices, error_mm, frame, stamp_ok = int(m[1]), int(m[2]), float(m[3]), m[4], m[5]
        # 64 × 48 points, 2 triangles per quad, less the quads at the NaN pixels.
        self.assertGreater(triangles, 5000, driver.stdout)
        self.assertLessEqual(triangles, 2 * 63 * 47)
        self.assertLessEqual(vertices, 64 * 48)
        self.assertLess(error_mm, 0.05, "the mesh is not on the driver's plane")
        self.assertEqual(frame, "PSM1_base")  # the scene frame; vertices stay in the sensor frame
        self.assertEqual(stamp_ok, "1", "the mesh's stamp is not one of the driver's clouds")

    def test_third_party_cloud_driver_feeds_perception_on_fastdds(self):
        self.run_perception("fastdds", 71)

    def test_third_party_cloud_driver_feeds_perception_on_cyclone(self):
        self.run_perception("cyclonedds", 72)

    def test_fastdds_palpate_with_raw_cyclone(self):
        self.run_graph("fastdds", 46)

    def test_cyclone_palpate_with_raw_cyclone(self):
        self.run_graph("cyclonedds", 47)


if __name__ == "__main__":
    CONTAINER, CLI, PEER, CLOUD = sys.argv.pop(1), sys.argv.pop(1), sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

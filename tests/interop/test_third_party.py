#!/usr/bin/python3
"""A raw-Cyclone peer built from the IDL alone (idlc C types, no palpate code) talks to
palpate components on both vendors: palpate → raw peer → palpate, fields intact.

usage: test_third_party.py CONTAINER CLI RAW_PEER
"""
import os
import re
import subprocess
import sys
import tempfile
import unittest

CONTAINER = CLI = PEER = None
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LOOPBACK = ("<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
            "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
            "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>"
            "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>")


class ThirdParty(unittest.TestCase):
    def run_graph(self, backend, domain):
        prefix = f"/tp{os.getpid()}_{domain}"
        graph = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
        graph.write(f"processes:\n  - name: src\n    components:\n"
                    f"      - {{type: palpate::JointStateSource, name: src, parameters: {{rate_hz: 200, joints: 3}},"
                    f" remap: {{joint_states: {prefix}/in}}}}\n")
        graph.close()
        self.addCleanup(os.unlink, graph.name)
        env = dict(os.environ, PALPATE_DOMAIN_ID=str(domain), CYCLONEDDS_URI=LOOPBACK)
        src = subprocess.Popen([CONTAINER, "--graph", graph.name, "--process", "src", "--backend", backend,
                                "--domain", str(domain)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, env=env)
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

    def test_fastdds_palpate_with_raw_cyclone(self):
        self.run_graph("fastdds", 46)

    def test_cyclone_palpate_with_raw_cyclone(self):
        self.run_graph("cyclonedds", 47)


if __name__ == "__main__":
    CONTAINER, CLI, PEER = sys.argv.pop(1), sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

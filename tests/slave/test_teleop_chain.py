#!/usr/bin/python3
"""MTM → teleop → PSM over loopback DDS in four processes: the simulated operator moves the
MTM handle 5 cm; the simulated PSM's tool tip follows by scale × that (0.2 → 1 cm).
(The clutch logic is tested in components/teleop/test.)

usage: test_teleop_chain.py CONTAINER CLI
"""
import os
import re
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTAINER = CLI = None
DOMAIN = 53


def position(cli, topic, env):
    out = subprocess.run([cli, "topic", "echo", topic, "-n", "1", "--wait", "5", "--duration", "10"],
                         capture_output=True, text=True, timeout=30, env=env).stdout
    xyz = [float(re.search(r"^    %s: (\S+)$" % k, out, re.M).group(1)) for k in "xyz"]
    return xyz


class TeleopChain(unittest.TestCase):
    def test_psm_follows_the_mtm_scaled(self):
        tmp = tempfile.mkdtemp()
        scenario = os.path.join(tmp, "hand.yaml")
        # The handle starts at q_start = [0, 0, 0.2, 0, 0, 0, 0]: p ≈ (0, −0.3273, −0.0594).
        with open(scenario, "w") as f:
            f.write("stiffness: 300\ndamping: 8\nmass: 0.3\npath:\n"
                    "  - {t: 0, p: [0, -0.3273, -0.0594]}\n  - {t: 14, p: [0, -0.3273, -0.0594]}\n"
                    "  - {t: 15, p: [0, -0.3773, -0.0594]}\n")
        graph = os.path.join(tmp, "graph.yaml")
        with open(graph, "w") as f:
            f.write(f"""
domain: {DOMAIN}
processes:
  - name: mtm
    backend: fastdds
    components:
      - {{type: palpate::MtmSim, name: mtm_sim, parameters: {{rate_hz: 500, scenario: {scenario}, start_on_command: true}}}}
      - {{type: palpate::MtmControl, name: mtm_control}}
  - name: teleop
    backend: cyclonedds
    components:
      - {{type: palpate::Teleop, name: teleop, parameters: {{scale: 0.2}}}}
  - name: psm
    backend: fastdds
    components:
      - {{type: palpate::PsmSim, name: psm_sim, parameters: {{rate_hz: 500}}}}
""")
        env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN))
        launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER],
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            # The hand holds still until t = 14 s of simulated time (which starts with the first
            # command, about when the graph is up), then moves for 1 s. The holding time leaves
            # room for a loaded machine: each sample is a CLI process that discovers the graph.
            start = time.time()
            time.sleep(2.0)
            mtm0 = position(CLI, "/MTMR/measured_cp", env)
            psm0 = position(CLI, "/PSM1/measured_cp", env)
            self.assertLess(time.time() - start, 13.5, "too slow to sample before the motion")
            time.sleep(max(0.0, 18.0 - (time.time() - start)))
            mtm1 = position(CLI, "/MTMR/measured_cp", env)
            psm1 = position(CLI, "/PSM1/measured_cp", env)
        finally:
            launcher.send_signal(2)
            out, _ = launcher.communicate(timeout=30)
        dm = [b - a for a, b in zip(mtm0, mtm1)]
        dp = [b - a for a, b in zip(psm0, psm1)]
        self.assertLess(dm[1], -0.03, f"the MTM handle did not move: {mtm0} → {mtm1}\n{out}")
        for k in range(3):  # R_SM = I: the tool moves 0.2 × the handle, axis by axis
            self.assertAlmostEqual(dp[k], 0.2 * dm[k], delta=0.0015, msg=f"axis {k}: MTM {dm} PSM {dp}")


if __name__ == "__main__":
    CONTAINER, CLI = sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

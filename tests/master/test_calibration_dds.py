#!/usr/bin/python3
"""The gravity calibration procedure, unchanged, drives the simulated MTM over DDS (mtm_sim in
its own process, as a real dVRK MTM would be) and identifies the same parameters as the
lock-step run of the same configurations.

usage: test_calibration_dds.py IDENTIFY CONTAINER
"""
import os
import subprocess
import sys
import tempfile
import unittest

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IDENTIFY = CONTAINER = None
DOMAIN = 50


class CalibrationOverDds(unittest.TestCase):
    def test_dds_calibration_matches_lockstep(self):
        tmp = tempfile.mkdtemp()
        graph = os.path.join(tmp, "graph.yaml")
        with open(graph, "w") as f:
            f.write("processes:\n  - name: mtm\n    backend: cyclonedds\n    components:\n"
                    "      - {type: palpate::MtmSim, name: mtm_sim, parameters: {rate_hz: 500}}\n")
        launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--domain", str(DOMAIN),
                                     "--container", CONTAINER], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    text=True)
        try:
            env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN))
            dds = subprocess.run([IDENTIFY, "--dds", "--backend", "fastdds", "--out", os.path.join(tmp, "dds.yaml"),
                                  "--configs", "12", "--held-out", "4", "--seed", "5"],
                                 capture_output=True, text=True, timeout=120, env=env)
        finally:
            launcher.send_signal(2)
            launcher.communicate(timeout=30)
        self.assertEqual(dds.returncode, 0, dds.stdout + dds.stderr)
        lock = subprocess.run([IDENTIFY, "--out", os.path.join(tmp, "lock.yaml"), "--configs", "12", "--held-out", "4",
                               "--seed", "5"], capture_output=True, text=True, timeout=120)
        self.assertEqual(lock.returncode, 0, lock.stderr)
        a = yaml.safe_load(open(os.path.join(tmp, "dds.yaml")))
        b = yaml.safe_load(open(os.path.join(tmp, "lock.yaml")))
        self.assertEqual(a["report"]["fit_samples"], 12, dds.stdout)
        for x, y in zip(a["report"]["prediction_max_Nm"], b["report"]["prediction_max_Nm"]):
            self.assertAlmostEqual(x, y, delta=0.02)
        # The fit is an honest one: the unmodeled effects leave a non-zero error.
        self.assertGreater(max(a["report"]["prediction_max_Nm"]), 0.01)


if __name__ == "__main__":
    IDENTIFY, CONTAINER = sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

#!/usr/bin/python3
"""With Fast DDS shared memory on (a QoS file's transport choice), a launched graph uses
/dev/shm while it runs and leaves no segment behind when it stops — even when one of its
processes was SIGKILLed and could not clean up itself.

usage: test_shared_memory.py CONTAINER
"""
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTAINER = None
DOMAIN = 48


def shm_files():
    return {f for f in os.listdir("/dev/shm") if f.startswith("fastrtps_")}


class SharedMemory(unittest.TestCase):
    def test_no_segments_left_after_a_killed_process(self):
        tmp = tempfile.mkdtemp()
        qos = os.path.join(tmp, "qos.yaml")
        with open(os.path.join(ROOT, "config", "qos.yaml")) as f:
            text = f.read().replace("shared_memory: false", "shared_memory: true")
        with open(qos, "w") as f:
            f.write(text)
        graph = os.path.join(tmp, "graph.yaml")
        with open(graph, "w") as f:
            f.write(f"""
domain: {DOMAIN}
qos_file: {qos}
processes:
  - name: arm
    backend: fastdds
    components:
      - {{type: palpate::JointStateSource, name: src, parameters: {{rate_hz: 500}}, remap: {{joint_states: /shm{os.getpid()}/js}}}}
  - name: relay
    backend: fastdds
    components:
      - {{type: palpate::JointStateRelay, name: relay, remap: {{input: /shm{os.getpid()}/js, output: /shm{os.getpid()}/out}}}}
""")
        before = shm_files()
        launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER],
                                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            deadline = time.time() + 20
            while time.time() < deadline and not (shm_files() - before):
                time.sleep(0.2)
            self.assertTrue(shm_files() - before, "the graph did not use Fast DDS shared memory")
            time.sleep(1.0)
            # The launcher's container child for process relay runs on relay's spec file.
            relay = subprocess.run(["pgrep", "-P", str(launcher.pid), "-f", "--", r"--spec [^ ]*/relay\.yaml "],
                                   capture_output=True, text=True).stdout.split()
            self.assertEqual(len(relay), 1, relay)
            os.kill(int(relay[0]), signal.SIGKILL)   # no chance to clean up
            out, _ = launcher.communicate(timeout=60)
        finally:
            if launcher.poll() is None:  # stop the graph the way a user would, so nothing is orphaned
                launcher.send_signal(signal.SIGINT)
                launcher.communicate(timeout=30)
        self.assertEqual(launcher.returncode, 1, out)  # restart: never, killed → failure
        self.assertIn("relay killed by signal", out)
        self.assertIn("[launch] stopped", out)
        left = shm_files() - before
        self.assertFalse(left, f"shared-memory segments left behind: {sorted(left)}")


if __name__ == "__main__":
    CONTAINER = sys.argv.pop(1)
    unittest.main(verbosity=2)

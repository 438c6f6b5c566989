#!/usr/bin/python3
"""Swapping sensors mid-run is a change of launch file: the sensed closed loop runs with its
sensor launched on its own (bringup/sensors/depth_camera.yaml); halfway, that launch is
stopped and another sensor file (bringup/sensors/recorded_organ.yaml, a recording played
back) is launched on the same topic. The graph keeps going: the loop never stalls, keeps its
rate, and perception meshes the new sensor's clouds for collision.

usage: test_sensor_swap.py CONTAINER MONITOR
"""
import csv
import os
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTAINER = MONITOR = None
DOMAIN = 73
DURATION = 16.0
SWAP_AT = 7.0  # s after the monitor starts


def launch(graph, env, log_name, tmp):
    log = open(os.path.join(tmp, log_name), "w")
    return subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER,
                             "--domain", str(DOMAIN)], stdout=log, stderr=subprocess.STDOUT, text=True, env=env)


def stop(p):
    if p.poll() is None:
        p.send_signal(2)
        p.wait(timeout=30)


class SensorSwap(unittest.TestCase):
    def test_swap_the_camera_for_a_recording_mid_run(self):
        tmp = tempfile.mkdtemp(prefix="palpate_swap_")
        graph = os.path.join(tmp, "graph.yaml")
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--sensed",
                        "--sensor", "none", "--domain", str(DOMAIN), "--out", graph], check=True)
        env = dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN))
        main = launch(graph, env, "main.log", tmp)
        camera = launch(os.path.join(ROOT, "bringup", "sensors", "depth_camera.yaml"), env, "camera.log", tmp)
        recording = None
        try:
            monitor = subprocess.Popen([MONITOR, "--out", tmp, "--duration", str(DURATION), "--quiet"], env=env,
                                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            time.sleep(SWAP_AT)
            stop(camera)  # the camera's process is gone ...
            self.assertEqual(camera.returncode, 0, open(os.path.join(tmp, "camera.log")).read())
            recording = launch(os.path.join(ROOT, "bringup", "sensors", "recorded_organ.yaml"), env,
                               "recording.log", tmp)  # ... and another sensor takes its topic
            out, _ = monitor.communicate(timeout=DURATION + 60)
            main_log = open(os.path.join(tmp, "main.log")).read()  # before the graph is stopped
            self.assertIsNone(main.poll(), "the graph stopped during the swap:\n" + main_log)
        finally:
            for p in (recording, camera, main):
                if p is not None:
                    stop(p)
        self.assertNotIn("restarting", main_log)
        self.assertNotIn("exited with code", main_log, main_log)
        self.assertNotIn("killed by signal", main_log, main_log)

        with open(os.path.join(tmp, "contact.csv")) as f:
            contact = list(csv.DictReader(f))
        with open(os.path.join(tmp, "status.csv")) as f:
            status = list(csv.DictReader(f))
        rows = lambda name: [r for r in status if r["name"] == name]
        camera_rows, player_rows, perception_rows = rows("depth_camera"), rows("recorded_organ"), rows("perception")
        self.assertTrue(camera_rows and player_rows and perception_rows, out)
        last_camera = max(float(r["t_rx_s"]) for r in camera_rows)
        first_player = min(float(r["t_rx_s"]) for r in player_rows)
        self.assertLess(last_camera, first_player + 1.0, "the two sensors ran at the same time")
        # Perception kept meshing: clouds from the recording became meshes after the swap.
        meshes_at_swap = max(int(r["cycles"]) for r in perception_rows if float(r["t_rx_s"]) <= first_player)
        meshes_end = max(int(r["cycles"]) for r in perception_rows)
        self.assertGreaterEqual(meshes_end - meshes_at_swap, 10, f"{meshes_at_swap} → {meshes_end} meshes")
        self.assertGreater(max(int(r["cycles"]) for r in player_rows), 20)
        # The loop never stalled: contact stamps at the loop's rate, no gap, across the swap.
        t = [float(r["t_stamp_s"]) for r in contact]
        self.assertGreater(len(t), 0.8 * 1000 * (t[-1] - t[0]), f"{len(t)} contacts in {t[-1] - t[0]:.1f} s")
        gap = max(b - a for a, b in zip(t, t[1:]))
        self.assertLess(gap, 0.1, f"the loop stalled for {gap:.3f} s")
        # ... and touched the sensed surface before and after the swap.
        t_rx = [float(r["t_rx_s"]) for r in contact]
        touched = [tr for tr, r in zip(t_rx, contact) if r["in_contact"] in ("1", "true", "True")]
        self.assertTrue(any(tr < last_camera for tr in touched), "no contact with the camera's mesh")
        self.assertTrue(any(tr > first_player + 0.5 for tr in touched), "no contact with the recording's mesh")
        print(f"swap: camera's last status {last_camera:.2f} s, recording's first {first_player:.2f} s; "
              f"perception meshes {meshes_at_swap} → {meshes_end}; {len(t)} contacts over {t[-1] - t[0]:.1f} s, "
              f"largest gap {gap * 1e3:.1f} ms")


if __name__ == "__main__":
    CONTAINER, MONITOR = sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

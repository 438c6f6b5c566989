#!/usr/bin/python3
"""A real-time process (the graph's `realtime:`, palpate_container --rt-priority --mlock): on
each vendor, every thread of the process — the vendor's receive and event threads, made by
the vendor after the policy was set, included — runs SCHED_FIFO at the priority, its memory
is locked, psm_sim's servo tick (a loop clock) runs one priority above, and collision's mesh
builder (off the loop) has gone back to SCHED_OTHER at nice 10. Without the privilege (CAP_SYS_NICE and CAP_IPC_LOCK dropped with setpriv), the process
warns, naming what was refused, and runs as it would without. An observer beside a real-time
loop (palpate_monitor --realtime) runs every thread at its own, lower priority.

usage: test_realtime.py CONTAINER MONITOR
"""
import os
import subprocess
import sys
import tempfile
import time
import unittest

CONTAINER = None
MONITOR = None
DOMAIN = 227
SPEC = """\
process: rt
components:
  - {type: palpate::Collision, name: collision, parameters: {scene: config/scenes/default.yaml}}
  - {type: palpate::PsmSim, name: psm_sim, parameters: {rate_hz: 1000}}
"""


def threads(pid):
    """[(tid, name, policy, priority, nice)] of a process."""
    out = []
    for tid in sorted(int(t) for t in os.listdir(f"/proc/{pid}/task")):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                name = f.read().strip()
            out.append((tid, name, os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority,
                        os.getpriority(os.PRIO_PROCESS, tid)))
        except (OSError, ProcessLookupError):
            pass
    return out


def locked_kB(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmLck:"):
                return int(line.split()[1])
    return 0


class Realtime(unittest.TestCase):
    def start(self, backend, prefix=()):
        spec = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
        spec.write(SPEC)
        spec.close()
        self.addCleanup(os.unlink, spec.name)
        log = tempfile.TemporaryFile("w+")
        p = subprocess.Popen(list(prefix) + [CONTAINER, "--spec", spec.name, "--backend", backend, "--domain", str(DOMAIN),
                                             "--duration", "5", "--rt-priority", "20", "--mlock"],
                             stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ, PALPATE_TRANSPORT="loopback"))
        time.sleep(2.5)  # configured, active, the vendor's threads made
        seen = threads(p.pid), locked_kB(p.pid)
        self.assertEqual(p.wait(timeout=30), 0)
        log.seek(0)
        return seen[0], seen[1], log.read()

    def test_every_thread_is_fifo_but_the_builder(self):
        for backend in ("fastdds", "cyclonedds"):
            with self.subTest(backend=backend):
                ts, locked, log = self.start(backend)
                self.assertIn("real-time: memory locked, SCHED_FIFO 20", log)
                self.assertGreater(len(ts), 3, ts)  # the vendor's threads are there
                builder = [t for t in ts if t[1] == "builder"]
                self.assertEqual(len(builder), 1, ts)
                self.assertEqual((builder[0][2], builder[0][4]), (os.SCHED_OTHER, 10), builder)
                # psm_sim's servo tick (a loop clock) one above its process's DDS threads.
                clock = [t for t in ts if t[1] == "psm_sim"]
                self.assertEqual([(t[2], t[3]) for t in clock], [(os.SCHED_FIFO, 21)], ts)
                others = [t for t in ts if t[1] not in ("builder", "psm_sim")]
                self.assertEqual([t for t in others if (t[2], t[3]) != (os.SCHED_FIFO, 20)], [],
                                 f"{backend}: threads not at SCHED_FIFO 20: {ts}")
                self.assertGreater(locked, 10_000, "VmLck: memory not locked")

    def test_monitor_threads_at_its_priority(self):
        for backend in ("fastdds", "cyclonedds"):
            with self.subTest(backend=backend):
                log = tempfile.TemporaryFile("w+")
                p = subprocess.Popen([MONITOR, "--backend", backend, "--domain", str(DOMAIN), "--quiet", "--duration", "4",
                                      "--realtime", "7"], stdout=log, stderr=subprocess.STDOUT,
                                     env=dict(os.environ, PALPATE_TRANSPORT="loopback"))
                time.sleep(2)
                ts = threads(p.pid)
                p.wait(timeout=30)  # exit 1: no loop ran, so no contact samples
                log.seek(0)
                out = log.read()
                self.assertIn("contact samples: 0", out)
                self.assertNotIn("refused", out)
                self.assertGreater(len(ts), 3, ts)  # the vendor's threads are there
                self.assertEqual([t for t in ts if (t[2], t[3]) != (os.SCHED_FIFO, 7)], [],
                                 f"{backend}: monitor threads not at SCHED_FIFO 7: {ts}")

    def test_not_permitted_warns_and_runs_as_before(self):
        drop = ["setpriv", "--inh-caps=-sys_nice,-ipc_lock", "--bounding-set=-sys_nice,-ipc_lock"]
        ts, locked, log = self.start("fastdds", drop)
        self.assertIn("real-time refused: SCHED_FIFO 20 (Operation not permitted); the process runs without it", log)
        self.assertIn("real-time refused: mlockall", log)
        self.assertIn("component(s) active", log)
        self.assertEqual([t for t in ts if t[2] != os.SCHED_OTHER], [], ts)
        self.assertEqual(locked, 0)


if __name__ == "__main__":
    CONTAINER = sys.argv.pop(1)
    MONITOR = sys.argv.pop(1)
    unittest.main(verbosity=2)

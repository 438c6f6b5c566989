#!/usr/bin/python3
"""Faults on the closed loop (issue 11), the short version of tools/fault_trials.py's
campaign: one trial per case, each a graph of its own on its own domain (180-189), the
tool pressing the organ when the fault comes.

  SIGKILL of collision, teleop and mtm_control; SIGSTOP (2 s) + SIGCONT of collision, teleop
  and mtm_control.

Each asserts: the haptic force stays finite and within mtm_control's bound; it fades to zero
within the stale-input deadline + fade (20 + 100 ms, plus the observer's slack) when the loss
makes the input stale, and mtm_sim's watchdog zeroes the efforts within its timeout when
mtm_control itself is gone; gravity compensation goes on while the input is stale; the
launcher restarts the killed process once and the loop comes back; the presses after it are
no harder than the ones before (re-engagement without a jump); after SIGCONT no burst of
stale samples shows as a force step larger than the loop's own.

usage: test_faults.py CONTAINER MONITOR
"""
import math
import os
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import fault_trials  # noqa: E402

CONTAINER = MONITOR = None
SLACK_S = 0.06          # the observer's receive path and the 1 kHz sampling
DOMAINS = iter(range(180, 190))


class FaultTest(unittest.TestCase):
    def trial(self, process, fault):
        r = fault_trials.run_trial(CONTAINER, MONITOR, process, fault, next(DOMAINS))
        print(r, flush=True)
        self.assertNotIn("error", r, r)
        self.assertEqual(r["non_finite"], 0, r)
        self.assertLessEqual(r["max_force_N"], fault_trials.FORCE_BOUND_N + 1e-4, r)  # CSV: 6 decimals
        self.assertGreater(r["force_at_fault_N"], 0.5, f"the tool was not pressing when the fault came: {r}")
        if fault == "kill":
            self.assertEqual(r["restarts"], 1, r)
        if process in fault_trials.STALE:
            self.assertLessEqual(r["fade_s"], fault_trials.DEADLINE_S + fault_trials.FADE_S + SLACK_S, r)
            self.assertTrue(r["gravity_held"], r)
        if process == "control":
            self.assertLessEqual(r["fade_s"], fault_trials.WATCHDOG_S + SLACK_S, r)
        self.assertTrue(math.isfinite(r["resume_s"]) and r["resume_s"] < 10, r)
        # The jumps the trials found before the re-engagement fixes: 3.36-4.40 N against
        # 2.81-2.86 N before the fault. A press on its own varies on this shared machine (3.14
        # against 2.87 N once in a full ./tests/run, right after the three-host test; 2.86/2.86
        # in five runs alone). 1.10 x + 0.1 N tells them apart (it would not catch the smaller
        # 3.10 against 2.81 N of teleop's absorb_ratio 0.5, which the campaign showed).
        self.assertLessEqual(r["peak_after_N"], 1.10 * r["peak_before_N"] + 0.1, r)
        return r

    def test_kill_collision(self):
        self.trial("collision", "kill")

    def test_kill_teleop(self):
        self.trial("teleop", "kill")

    def test_kill_mtm_control(self):
        self.trial("control", "kill")

    def test_stop_teleop(self):
        self.trial("teleop", "stop")

    def test_stop_mtm_control(self):
        r = self.trial("control", "stop")
        self.assertLessEqual(r["step_after_cont_N"], max(2 * r["step_normal_N"], 0.5), r)

    def test_stop_collision(self):
        r = self.trial("collision", "stop")
        # Samples queued while it was stopped must not replay as a force step.
        self.assertLessEqual(r["step_after_cont_N"], max(2 * r["step_normal_N"], 0.5), r)


if __name__ == "__main__":
    CONTAINER, MONITOR = sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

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
import os
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import fault_trials  # noqa: E402

CONTAINER = MONITOR = None
DOMAINS = iter(range(180, 190))


class FaultTest(unittest.TestCase):
    def trial(self, process, fault):
        r = fault_trials.run_trial(CONTAINER, MONITOR, process, fault, next(DOMAINS))
        print(r, flush=True)
        # The requirements, and the campaign's table, are fault_trials.violations.
        self.assertEqual(fault_trials.violations(r), [], r)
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
        self.trial("control", "stop")

    def test_stop_collision(self):
        self.trial("collision", "stop")


if __name__ == "__main__":
    CONTAINER, MONITOR = sys.argv.pop(1), sys.argv.pop(1)
    unittest.main(verbosity=2)

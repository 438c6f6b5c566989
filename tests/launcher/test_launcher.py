#!/usr/bin/python3
"""Tests for the launcher: the package bringup/palpate_launch by import, and its entry
point bringup/launch as a user runs it.

Run from the repository root:
    /usr/bin/python3 -m unittest tests/launcher/test_launcher.py -v
    /usr/bin/python3 tests/launcher/test_launcher.py

Only `command:` processes and a fake container script are used, so nothing
needs to be built.  Every process started by a test carries a marker variable
in its environment; after each test no process with that marker may be left.
"""

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
LAUNCH = os.path.join(REPO, "bringup", "launch")
sys.path.insert(0, os.path.join(REPO, "bringup"))

from palpate_launch import cli, describe, docs, graph as graph_mod, locate, supervisor  # noqa: E402
from palpate_launch.errors import ConfigError  # noqa: E402
PYTHON = "/usr/bin/python3"
MARK_VAR = "LAUNCHER_TEST_MARK"


def q(path):
    """Quote a path for use inside a /bin/sh script."""
    return "'" + path.replace("'", "'\\''") + "'"


def read(path):
    with open(path) as f:
        return f.read()


def pid_exists(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class LauncherTest(unittest.TestCase):

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="palpate-launch-test-")
        self.dir = self._tmp.name
        self.mark = "%s-%d" % (self.dir, os.getpid())
        # A fake `fastdds` first on PATH: records that `fastdds shm clean` ran
        # and keeps the tests fast.
        self.bin = os.path.join(self.dir, "bin")
        os.mkdir(self.bin)
        self.shm_log = os.path.join(self.dir, "fastdds-calls")
        self.write_exe(os.path.join(self.bin, "fastdds"),
                       "#!/bin/sh\necho \"$@\" >> %s\nexit ${FAKE_FASTDDS_RC:-0}\n" % q(self.shm_log))
        self.addCleanup(self._tmp.cleanup)
        self.addCleanup(self.kill_leftovers)

    # -- helpers -------------------------------------------------------------
    def path(self, name):
        return os.path.join(self.dir, name)

    def write_exe(self, path, text):
        with open(path, "w") as f:
            f.write(text)
        os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
        return path

    def write_graph(self, text, name="graph.yaml"):
        p = self.path(name)
        with open(p, "w") as f:
            f.write(textwrap.dedent(text))
        return p

    def env(self, **extra):
        env = {k: v for k, v in os.environ.items() if not k.startswith("PALPATE_")}
        env["PATH"] = self.bin + os.pathsep + env.get("PATH", "/usr/bin:/bin")
        env[MARK_VAR] = self.mark
        env.update(extra)
        return env

    def launch(self, graph, *args, env=None, timeout=20):
        start = time.monotonic()
        r = subprocess.run([LAUNCH, graph] + list(args), stdin=subprocess.DEVNULL,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           env=env or self.env(), timeout=timeout, text=True, errors="replace")
        r.elapsed = time.monotonic() - start
        return r

    def marked_processes(self):
        """Pids of live (non-zombie) processes started by this test."""
        needle = ("%s=%s" % (MARK_VAR, self.mark)).encode()
        found = []
        for entry in os.listdir("/proc"):
            if not entry.isdigit() or int(entry) == os.getpid():
                continue
            try:
                with open("/proc/%s/environ" % entry, "rb") as f:
                    environ = f.read().split(b"\0")
            except OSError:
                continue
            if needle in environ:
                found.append(int(entry))
        return found

    def kill_leftovers(self):
        for pid in self.marked_processes():
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass

    def wait_for_files(self, paths, timeout=5.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(os.path.exists(p) and read(p).strip() for p in paths):
                return
            time.sleep(0.02)
        self.fail("timed out waiting for %s" % paths)

    def read_pids(self, paths):
        return [int(read(p).split()[0]) for p in paths]

    def assertNoProcesses(self, pids, result=None):
        for pid in pids:
            with self.assertRaises(ProcessLookupError,
                                   msg="pid %d still exists\n%s" % (pid, result and result.stdout)):
                os.kill(pid, 0)
        self.assertEqual(self.marked_processes(), [], "processes left behind")

    def assertShmCleaned(self):
        with open(self.shm_log) as f:
            self.assertIn("shm clean", f.read())

    def sleeper(self, name, extra=""):
        """A process that writes its pid to NAME.pid and then sleeps."""
        pidfile = self.path(name + ".pid")
        script = "%s echo $$ > %s; exec sleep 30" % (extra, q(pidfile))
        return pidfile, "  - name: %s\n    command: [\"/bin/sh\", \"-c\", %s]\n" % (
            name, json.dumps(script))

    # -- validation ----------------------------------------------------------
    def test_validation_errors(self):
        ok_cmd = 'command: ["/bin/true"]'
        cases = [
            ("invalid YAML", "processes: [\n  - name: a\n", "invalid YAML"),
            ("not a mapping", "- a\n- b\n", "processes"),
            ("missing processes", "domain: 3\n", "processes"),
            ("empty processes", "processes: []\n", "processes"),
            ("unknown top-level key", "colour: red\nprocesses:\n  - name: a\n    %s\n" % ok_cmd,
             "colour"),
            ("unknown process key", "processes:\n  - name: a\n    flavour: x\n    %s\n" % ok_cmd,
             "processes[0].flavour"),
            ("missing name", "processes:\n  - %s\n" % ok_cmd, "processes[0].name"),
            ("nice out of range", "processes:\n  - name: a\n    nice: 25\n    %s\n" % ok_cmd,
             "processes[0].nice"),
            ("realtime on a command", "processes:\n  - name: a\n    realtime: {priority: 40}\n    %s\n" % ok_cmd,
             "processes[0].realtime: only a 'components' process"),
            ("realtime priority out of range",
             "processes:\n  - name: a\n    realtime: {priority: 99}\n    components: [{type: T, name: n}]\n",
             "processes[0].realtime.priority: expected an integer 1..98"),
            ("realtime without priority",
             "processes:\n  - name: a\n    realtime: {cpus: [0]}\n    components: [{type: T, name: n}]\n",
             "processes[0].realtime.priority"),
            ("realtime unknown key",
             "processes:\n  - name: a\n    realtime: {priority: 40, policy: rr}\n    components: [{type: T, name: n}]\n",
             "unknown key 'policy'"),
            ("realtime cpu not on this machine",
             "processes:\n  - name: a\n    realtime: {priority: 40, cpus: [4096]}\n    components: [{type: T, name: n}]\n",
             "processes[0].realtime.cpus: expected a list of distinct CPU numbers"),
            ("realtime lock_memory not a bool",
             "processes:\n  - name: a\n    realtime: {priority: 40, lock_memory: yes please}\n"
             "    components: [{type: T, name: n}]\n", "processes[0].realtime.lock_memory"),
            ("realtime and nice",
             "processes:\n  - name: a\n    nice: 5\n    realtime: {priority: 40}\n    components: [{type: T, name: n}]\n",
             "'realtime' and 'nice' exclude each other"),
            ("invalid name", "processes:\n  - name: 'bad name!'\n    %s\n" % ok_cmd,
             "processes[0].name"),
            ("duplicate name", "processes:\n  - name: a\n    %s\n  - name: a\n    %s\n"
             % (ok_cmd, ok_cmd), "processes[1].name"),
            ("duplicate YAML key", "processes:\n  - name: a\n    name: b\n    %s\n" % ok_cmd,
             "duplicate key"),
            # fuzz/regressions/graph_py/map_tag_on_a_scalar (found by fuzz/graph_py_fuzz.py): the
            # duplicate-key check read a scalar as a mapping's pairs, a ValueError.
            ("!!map on a scalar", "processes:\n  - !!map name: a\n", "expected a mapping node"),
            # fuzz/regressions/graph_py/int_tag_on_a_word and deep_nesting (found by
            # fuzz/graph_py_fuzz.py): PyYAML's ValueError (KeyError, AttributeError for other
            # tags) and RecursionError escaped load_graph.
            ("!!int on a word", "processes: [!!int x]\n", "invalid YAML: ValueError"),
            ("nesting past the recursion limit", "processes: " + "[" * 600 + "]" * 600 + "\n",
             "invalid YAML: RecursionError"),
            ("bad backend", "processes:\n  - name: a\n    backend: rti\n    %s\n" % ok_cmd,
             "processes[0].backend"),
            ("bad restart", "processes:\n  - name: a\n    restart: sometimes\n    %s\n" % ok_cmd,
             "processes[0].restart"),
            ("bad max_restarts", "processes:\n  - name: a\n    max_restarts: -1\n    %s\n" % ok_cmd,
             "processes[0].max_restarts"),
            ("domain too large", "domain: 233\nprocesses:\n  - name: a\n    %s\n" % ok_cmd, "domain"),
            ("domain negative", "domain: -1\nprocesses:\n  - name: a\n    %s\n" % ok_cmd, "domain"),
            ("domain not int", "domain: seven\nprocesses:\n  - name: a\n    %s\n" % ok_cmd, "domain"),
            ("both components and command",
             "processes:\n  - name: a\n    %s\n    components: [{type: T, name: n}]\n" % ok_cmd,
             "'components' and 'command'"),
            ("neither components nor command", "processes:\n  - name: a\n", "'components' or 'command'"),
            ("component without type", "processes:\n  - name: a\n    components: [{name: n}]\n",
             "processes[0].components[0].type"),
            ("component without name", "processes:\n  - name: a\n    components: [{type: T}]\n",
             "processes[0].components[0].name"),
            ("command is a string", "processes:\n  - name: a\n    command: 'echo hi'\n",
             "processes[0].command"),
            ("empty command", "processes:\n  - name: a\n    command: []\n", "processes[0].command"),
            ("env not a mapping", "processes:\n  - name: a\n    %s\n    env: [A]\n" % ok_cmd,
             "processes[0].env"),
            ("missing qos file (relative to repo root)",
             "qos_file: config/no-such-qos-file.yaml\nprocesses:\n  - name: a\n    %s\n" % ok_cmd,
             os.path.join(REPO, "config", "no-such-qos-file.yaml")),
        ]
        for title, text, expected in cases:
            with self.subTest(title):
                graph = self.write_graph(text)
                with self.assertRaises(ConfigError) as raised:
                    graph_mod.load_graph(graph, environ={}, root=REPO, cwd=self.dir)
                self.assertIn(graph, str(raised.exception))
                self.assertIn(expected, str(raised.exception))
                for extra in (["--check"], []):
                    r = self.launch(graph, *extra)
                    self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
                    self.assertIn(graph, r.stderr)
                    self.assertIn(expected, r.stderr)
                    self.assertEqual(r.stdout, "")

    def test_unreadable_graph(self):
        missing = self.path("does-not-exist.yaml")
        r = self.launch(missing)
        self.assertEqual(r.returncode, 2)
        self.assertIn(missing, r.stderr)

    def test_command_line_errors(self):
        graph = self.write_graph('processes:\n  - name: a\n    command: ["/bin/true"]\n')
        r = self.launch(graph, "--domain", "500")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--domain", r.stderr)
        r = self.launch(graph, env=self.env(PALPATE_DDS_BACKEND="rti"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("PALPATE_DDS_BACKEND", r.stderr)
        r = self.launch(graph, "--backend", "rti")
        self.assertEqual(r.returncode, 2)

    def test_nothing_started_when_invalid(self):
        marker = self.path("started")
        graph = self.write_graph("""\
            processes:
              - name: good
                command: ["/bin/sh", "-c", "touch %s"]
              - name: bad
                restart: sometimes
                command: ["/bin/true"]
            """ % marker)
        r = self.launch(graph)
        self.assertEqual(r.returncode, 2)
        self.assertIn("processes[1].restart", r.stderr)
        self.assertFalse(os.path.exists(marker))

    def test_missing_container(self):
        graph = self.write_graph("processes:\n  - name: a\n    components: [{type: T, name: n}]\n")
        missing = self.path("no-container")
        r = self.launch(graph, "--container", missing)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--container", r.stderr)
        self.assertIn(missing, r.stderr)
        r = self.launch(graph, env=self.env(PALPATE_CONTAINER=missing))
        self.assertEqual(r.returncode, 2)
        self.assertIn("PALPATE_CONTAINER", r.stderr)

    def test_check_ok(self):
        graph = self.write_graph("""\
            domain: 7
            processes:
              - name: source
                backend: cyclonedds
                restart: on-failure
                components:
                  - type: palpate::JointStateSource
                    name: mtm_source
                    parameters: {rate_hz: 1000}
              - name: shell
                command: ["/bin/sh", "-c", "touch %s"]
                env: {FOO: bar}
            """ % self.path("started"))
        r = self.launch(graph, "--check")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.strip(), "ok: 2 processes")
        self.assertFalse(os.path.exists(self.path("started")))

    # -- running -------------------------------------------------------------
    def test_log_forwarding_and_exit_zero(self):
        graph = self.write_graph("""\
            processes:
              - name: alpha
                command: ["/bin/sh", "-c", "echo hello; echo oops >&2; printf 'no newline'"]
              - name: beta
                command: ["%s", "-c", "print('from python')"]
            """ % PYTHON)
        r = self.launch(graph)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = r.stdout.splitlines()
        for expected in ("[alpha] hello", "[alpha] oops", "[alpha] no newline",
                         "[beta] from python", "[launch] alpha exited with code 0",
                         "[launch] beta exited with code 0", "[launch] stopped"):
            self.assertIn(expected, lines)
        self.assertEqual(lines[-1], "[launch] stopped")
        # A child's output is forwarded before its exit is reported.
        self.assertLess(lines.index("[alpha] hello"), lines.index("[launch] alpha exited with code 0"))
        self.assertLess(r.elapsed, 5)
        self.assertShmCleaned()

    def test_failure_without_restart_stops_everything(self):
        pidfile, sleeper = self.sleeper("sleeper")
        graph = self.write_graph(
            "processes:\n" + sleeper +
            "  - name: bad\n    command: [\"/bin/sh\", \"-c\", \"sleep 0.3; exit 3\"]\n")
        r = self.launch(graph)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("[launch] bad exited with code 3", r.stdout)
        self.assertIn("[launch] stopped", r.stdout)
        self.assertNotIn("restarting", r.stdout)
        self.assertNoProcesses(self.read_pids([pidfile]), r)

    def test_killed_by_signal_reported(self):
        graph = self.write_graph('processes:\n  - name: k\n    command: ["/bin/sh", "-c", "kill -9 $$"]\n')
        r = self.launch(graph)
        self.assertEqual(r.returncode, 1)
        self.assertIn("[launch] k killed by signal 9", r.stdout)

    def test_restart_on_failure_then_success(self):
        counter = self.path("counter")
        # Each run says which restart it is and what the state directory kept from the runs before.
        script = ("n=$(cat %s 2>/dev/null || echo 0); n=$((n+1)); echo $n > %s; "
                  "echo run $n restart $PALPATE_RESTART_COUNT kept $(cat \"$PALPATE_STATE_DIR/k\" 2>/dev/null); "
                  "echo $n >> \"$PALPATE_STATE_DIR/k\"; "
                  "[ $n -ge 3 ] && exit 0; exit 1") % (q(counter), q(counter))
        graph = self.write_graph(
            "processes:\n  - name: flaky\n    restart: on-failure\n"
            "    command: [\"/bin/sh\", \"-c\", %s]\n" % json.dumps(script))
        r = self.launch(graph)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(read(counter).strip(), "3")
        for expected in ("[flaky] run 1 restart 0 kept", "[flaky] run 2 restart 1 kept 1", "[flaky] run 3 restart 2 kept 1 2",
                         "[launch] flaky exited with code 1",
                         "[launch] restarting flaky (1/5)", "[launch] restarting flaky (2/5)",
                         "[launch] flaky exited with code 0"):
            self.assertIn(expected, r.stdout.splitlines())
        self.assertNotIn("restarting flaky (3/5)", r.stdout)
        self.assertGreaterEqual(r.elapsed, 2 * 0.5)   # restart delay applied

    def test_restart_exhausted(self):
        counter = self.path("counter")
        graph = self.write_graph("""\
            processes:
              - name: doomed
                restart: on-failure
                max_restarts: 2
                command: ["/bin/sh", "-c", "echo x >> %s; exit 4"]
            """ % counter)
        r = self.launch(graph)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertEqual(len(read(counter).split()), 3)   # first run + 2 restarts
        self.assertIn("[launch] restarting doomed (2/2)", r.stdout)
        self.assertNotIn("(3/2)", r.stdout)
        self.assertIn("[launch] stopped", r.stdout)

    def test_restart_always(self):
        counter = self.path("counter")
        graph = self.write_graph("""\
            processes:
              - name: again
                restart: always
                max_restarts: 1
                command: ["/bin/sh", "-c", "echo x >> %s; exit 0"]
            """ % counter)
        r = self.launch(graph)
        self.assertEqual(len(read(counter).split()), 2)
        self.assertIn("[launch] restarting again (1/1)", r.stdout)
        self.assertEqual(r.returncode, 1)   # restarts exhausted

    def test_duration_stops_children_no_orphans(self):
        pid_a, proc_a = self.sleeper("a")
        pid_b, proc_b = self.sleeper("b")
        # c runs a grandchild in its process group; d exits at once but leaves
        # an orphaned background grandchild (which ignores SIGINT, as
        # asynchronous commands of a non-interactive shell do).
        grandchild = self.path("grandchild.pid")
        orphan = self.path("orphan.pid")
        script_c = "sh -c 'echo $$ > %s; exec sleep 30'; exit 0" % grandchild
        script_d = "sleep 30 & echo $! > %s; exit 0" % q(orphan)
        graph = self.write_graph(
            "processes:\n" + proc_a + proc_b +
            "  - name: c\n    command: [\"/bin/sh\", \"-c\", %s]\n" % json.dumps(script_c) +
            "  - name: d\n    command: [\"/bin/sh\", \"-c\", %s]\n" % json.dumps(script_d))
        r = self.launch(graph, "--duration", "0.7")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertGreaterEqual(r.elapsed, 0.7)
        self.assertLess(r.elapsed, 4)
        self.assertIn("[launch] stopped", r.stdout)
        self.assertIn("[launch] a killed by signal 2 (SIGINT)", r.stdout)
        self.assertNoProcesses(self.read_pids([pid_a, pid_b, grandchild, orphan]), r)
        self.assertShmCleaned()

    def _stop_by_signal(self, signum):
        pid_a, proc_a = self.sleeper("a")
        pid_b, proc_b = self.sleeper("b")
        graph = self.write_graph("processes:\n" + proc_a + proc_b)
        p = subprocess.Popen([LAUNCH, graph], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, env=self.env(), text=True)
        try:
            self.wait_for_files([pid_a, pid_b])
            pids = self.read_pids([pid_a, pid_b])
            for pid in pids:
                self.assertTrue(pid_exists(pid))
            p.send_signal(signum)
            out, err = p.communicate(timeout=10)
        finally:
            if p.poll() is None:
                p.kill()
                p.communicate()
        self.assertEqual(p.returncode, 0, out + err)
        self.assertIn("[launch] stopped", out)
        self.assertNoProcesses(pids)
        self.assertShmCleaned()

    def test_sigterm_stops_everything(self):
        self._stop_by_signal(signal.SIGTERM)

    def test_sigint_stops_everything(self):
        self._stop_by_signal(signal.SIGINT)

    def test_child_ignoring_sigint_is_stopped_by_sigterm(self):
        # The default timeouts: SIGTERM 5 s after SIGINT.
        pidfile, proc = self.sleeper("stubborn", extra="trap '' INT;")
        graph = self.write_graph("processes:\n" + proc)
        r = self.launch(graph, "--duration", "0.3")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertGreaterEqual(r.elapsed, 0.3 + supervisor.DEFAULT_SIGTERM_TIMEOUT_S - 0.5)
        self.assertLess(r.elapsed, 0.3 + supervisor.DEFAULT_SIGTERM_TIMEOUT_S + 1.5)
        self.assertIn("[launch] stubborn did not stop within 5 s of SIGINT, sending SIGTERM", r.stdout)
        self.assertIn("[launch] stubborn killed by signal 15 (SIGTERM)", r.stdout)
        self.assertNotIn("SIGKILL", r.stdout)
        self.assertNoProcesses(self.read_pids([pidfile]), r)

    def test_child_ignoring_sigint_and_sigterm_is_killed(self):
        pidfile, proc = self.sleeper("stubborn", extra="trap '' INT TERM;")
        polite, proc_polite = self.sleeper("polite")
        graph = self.write_graph("processes:\n" + proc + proc_polite)
        r = self.launch(graph, "--duration", "0.3", "--sigterm-timeout", "0.6", "--sigkill-timeout", "0.4")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertGreaterEqual(r.elapsed, 0.3 + 0.6 + 0.4)
        self.assertLess(r.elapsed, 0.3 + 0.6 + 0.4 + 1.5)
        lines = r.stdout.splitlines()
        for expected in ("[launch] polite killed by signal 2 (SIGINT)",
                         "[launch] stubborn did not stop within 0.6 s of SIGINT, sending SIGTERM",
                         "[launch] stubborn did not stop within 0.4 s of SIGTERM, sending SIGKILL",
                         "[launch] stubborn killed by signal 9 (SIGKILL)"):
            self.assertIn(expected, lines)
        self.assertNoProcesses(self.read_pids([pidfile, polite]), r)

    def test_second_signal_sends_sigkill_at_once(self):
        pidfile, proc = self.sleeper("stubborn", extra="trap '' INT TERM;")
        graph = self.write_graph("processes:\n" + proc)
        p = subprocess.Popen([LAUNCH, graph], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, env=self.env(), text=True)
        try:
            self.wait_for_files([pidfile])
            start = time.monotonic()
            p.send_signal(signal.SIGINT)
            time.sleep(0.5)
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=10)
            elapsed = time.monotonic() - start
        finally:
            if p.poll() is None:
                p.kill()
                p.communicate()
        self.assertEqual(p.returncode, 0, out + err)
        self.assertLess(elapsed, 3)
        self.assertIn("[launch] a second signal while stopping: sending SIGKILL to stubborn", out)
        self.assertIn("[launch] stubborn killed by signal 9 (SIGKILL)", out)
        self.assertNoProcesses(self.read_pids([pidfile]))

    def test_shm_clean_failure_ignored(self):
        graph = self.write_graph('processes:\n  - name: a\n    command: ["/bin/true"]\n')
        r = self.launch(graph, env=self.env(FAKE_FASTDDS_RC="1"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertShmCleaned()
        self.assertIn("[launch] stopped", r.stdout)

    def test_palpate_environment(self):
        dump = ("import json, os, sys; json.dump({k: v for k, v in os.environ.items() "
                "if k.startswith('PALPATE_') or k == 'FOO'}, open(sys.argv[1], 'w'))")
        graph = self.write_graph("""\
            domain: 7
            processes:
              - name: first
                command: ["%s", "-c", "%s", "%s"]
                env: {FOO: bar}
              - name: second
                backend: fastdds
                command: ["%s", "-c", "%s", "%s"]
            """ % (PYTHON, dump, self.path("first.json"), PYTHON, dump, self.path("second.json")))
        r = self.launch(graph, "--backend", "cyclonedds")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        first = json.loads(read(self.path("first.json")))
        second = json.loads(read(self.path("second.json")))
        # One state directory per launch, the same for every process, gone after the stop.
        state_dir = first.pop("PALPATE_STATE_DIR")
        self.assertEqual(second.pop("PALPATE_STATE_DIR"), state_dir)
        self.assertFalse(os.path.exists(state_dir), "state directory left behind")
        self.assertEqual(first, {"PALPATE_DDS_BACKEND": "cyclonedds", "PALPATE_DOMAIN_ID": "7",
                                 "PALPATE_PROCESS_NAME": "first", "PALPATE_RESTART_COUNT": "0", "FOO": "bar"})
        self.assertEqual(second, {"PALPATE_DDS_BACKEND": "fastdds", "PALPATE_DOMAIN_ID": "7",
                                  "PALPATE_PROCESS_NAME": "second", "PALPATE_RESTART_COUNT": "0"})
        # --domain overrides the file, PALPATE_DDS_BACKEND is the default backend.
        r = self.launch(graph, "--domain", "42", env=self.env(PALPATE_DDS_BACKEND="cyclonedds"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        first = json.loads(read(self.path("first.json")))
        self.assertEqual(first["PALPATE_DOMAIN_ID"], "42")
        self.assertEqual(first["PALPATE_DDS_BACKEND"], "cyclonedds")

    def test_nice_lowers_the_process_priority(self):
        dump = "import os, sys; open(sys.argv[1], 'w').write(str(os.getpriority(os.PRIO_PROCESS, 0)))"
        graph = self.write_graph("""\
            processes:
              - name: low
                nice: 7
                command: ["%s", "-c", "%s", "%s"]
              - name: normal
                command: ["%s", "-c", "%s", "%s"]
            """ % (PYTHON, dump, self.path("low.txt"), PYTHON, dump, self.path("normal.txt")))
        r = self.launch(graph)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        base = os.getpriority(os.PRIO_PROCESS, 0)
        self.assertEqual(int(read(self.path("low.txt"))), min(19, base + 7))
        self.assertEqual(int(read(self.path("normal.txt"))), base)

    def test_container_argv(self):
        out = self.path("container-argv.json")
        fake = self.write_exe(self.path("fake_container"), textwrap.dedent("""\
            #!%s
            import json, os, sys, yaml
            json.dump({"argv": sys.argv[1:], "spec": yaml.safe_load(open(sys.argv[2])),
                       "env": {k: v for k, v in os.environ.items() if k.startswith("PALPATE_")}},
                      open(%r, "w"))
            """ % (PYTHON, out)))
        qos = self.path("qos.yaml")
        with open(qos, "w") as f:
            f.write("{}\n")
        text = """\
            domain: 7
            %s
            processes:
              - name: source
                backend: cyclonedds
                qos_overrides: {/a/js: loop}
                components:
                  - type: palpate::JointStateSource
                    name: mtm_source
                    parameters: {rate_hz: 1000}
                    remap: {joint_states: /a/js}
              - name: echo
                command: ["/bin/true"]
            """
        graph = self.write_graph(text % ("qos_file: " + qos))
        r = self.launch(graph, "--container", fake)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = json.loads(read(out))
        spec_file = got["argv"][1]
        self.assertEqual(got["argv"], ["--spec", spec_file, "--backend", "cyclonedds", "--domain", "7",
                                       "--qos", qos])
        self.assertEqual(os.path.basename(spec_file), "source.yaml")
        self.assertFalse(os.path.exists(os.path.dirname(spec_file)), "spec directory left behind")
        self.assertEqual(got["spec"], {
            "process": "source",
            "components": [{"type": "palpate::JointStateSource", "name": "mtm_source",
                            "parameters": {"rate_hz": 1000}, "remap": {"joint_states": "/a/js"}}],
            "qos_overrides": {"/a/js": "loop"}})
        self.assertTrue(got["env"].pop("PALPATE_STATE_DIR").startswith(tempfile.gettempdir()))
        self.assertEqual(got["env"], {"PALPATE_DDS_BACKEND": "cyclonedds", "PALPATE_DOMAIN_ID": "7",
                                      "PALPATE_PROCESS_NAME": "source", "PALPATE_RESTART_COUNT": "0"})
        # --print-spec prints the same spec, and is what the package's process_spec returns.
        printed = subprocess.run([LAUNCH, graph, "--print-spec", "source"], capture_output=True, text=True,
                                 env=self.env(), check=True).stdout
        self.assertEqual(yaml.safe_load(printed), got["spec"])
        self.assertEqual(graph_mod.process_spec(graph_mod.load_graph(graph, environ={}), "source"), got["spec"])
        r = self.launch(graph, "--print-spec", "echo")
        self.assertEqual(r.returncode, 2)
        self.assertIn("runs a command", r.stderr)
        os.unlink(out)

        # A real-time process: its settings on the container's command line.
        ind = " " * 16
        rt = text.replace(ind + "backend: cyclonedds\n", ind + "backend: cyclonedds\n" + ind + "realtime: {priority: 41, cpus: [0]}\n", 1)
        self.assertNotEqual(rt, text)
        r = self.launch(self.write_graph(rt % "", name="rt.yaml"), "--container", fake)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = json.loads(read(out))
        self.assertEqual(got["argv"][2:], ["--backend", "cyclonedds", "--domain", "7",
                                           "--rt-priority", "41", "--mlock", "--cpus", "0"])
        os.unlink(out)

        # Without a qos_file there is no --qos; PALPATE_CONTAINER is honoured.
        graph = self.write_graph(text % "", name="noqos.yaml")
        r = self.launch(graph, "--domain", "3", env=self.env(PALPATE_CONTAINER=fake))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = json.loads(read(out))
        self.assertEqual(got["argv"], ["--spec", got["argv"][1], "--backend", "cyclonedds", "--domain", "3"])


def ports(process, components, status_profile="status"):
    """A --ports-json answer: components = [(name, type, [(port, topic, ros_type, direction, qos)])]."""
    def port(port, topic, ros_type, direction, qos):
        return {"port": port, "topic": topic, "ros_type": ros_type, "direction": direction, "qos": qos,
                "type": ros_type.replace("/msg/", "::msg::dds_::") + "_"}
    return {"process": process,
            "components": [{"name": n, "type": t, "ports": [port(*x) for x in ps], "parameters": []}
                           for n, t, ps in components],
            "container_ports": [port("status", "/palpate/status", "palpate_msgs/msg/ComponentStatus", "out",
                                     status_profile)]}


class PackageTest(unittest.TestCase):
    """The package by import: paths, the schema, the spec, the description, the docs."""

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="palpate-launch-pkg-")
        self.addCleanup(self._tmp.cleanup)
        self.dir = os.path.realpath(self._tmp.name)

    def touch(self, *parts, executable=False, text=""):
        path = os.path.join(self.dir, *parts)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)
        if executable:
            os.chmod(path, 0o755)
        return path

    def graph(self, text, cwd=None, root=None):
        path = self.touch("g.yaml", text=textwrap.dedent(text))
        return graph_mod.load_graph(path, environ={}, cwd=cwd or self.dir, root=root or self.dir)

    # -- security: ------------------------------------------------------------
    def test_a_secured_graph_sets_every_process_s_security_variables(self):
        self.touch("ks", "public", "ca.cert.pem", text="x")
        body = """\
            security: {keystore: ks, observers: [/palpate/monitor]}
            processes:
              - {name: mtm, backend: fastdds, command: [/bin/true]}
              - {name: control, backend: fastdds, enclave: /console/control, command: [/bin/true]}
            """
        g = self.graph(body)
        self.assertEqual(g["security"], {"keystore": os.path.join(self.dir, "ks"), "observers": ["/palpate/monitor"]})
        mtm, control = g["processes"]
        self.assertEqual(mtm["env"]["ROS_SECURITY_ENCLAVE_OVERRIDE"], "/palpate/mtm")
        self.assertEqual(control["env"]["ROS_SECURITY_ENCLAVE_OVERRIDE"], "/console/control")
        for p in (mtm, control):
            self.assertEqual((p["env"]["ROS_SECURITY_ENABLE"], p["env"]["ROS_SECURITY_STRATEGY"],
                              p["env"]["ROS_SECURITY_KEYSTORE"]), ("true", "Enforce", os.path.join(self.dir, "ks")))
        refusals = [
            ("processes:\n  - {name: a, backend: fastdds, command: [/bin/true]}\n  - {name: b, backend: cyclonedds, command: [/bin/true]}\n",
             "a secured graph runs on one DDS vendor, this one mixes cyclonedds and fastdds"),
            ("processes:\n  - {name: a, command: [/bin/true], env: {ROS_SECURITY_ENABLE: 'false'}}\n",
             "processes[0].env.ROS_SECURITY_ENABLE: a secured graph sets the security variables itself"),
            ("domain: 231\nprocesses:\n  - {name: a, command: [/bin/true]}\n", "a secured graph runs on domains 0..230"),
            ("processes:\n  - {name: a, enclave: palpate, command: [/bin/true]}\n", "expected an enclave path"),
        ]
        for tail, message in refusals:
            with self.subTest(message=message):
                with self.assertRaises(ConfigError) as raised:
                    self.graph("security: {keystore: ks}\n" + tail)
                self.assertIn(message, str(raised.exception))
        with self.assertRaises(ConfigError) as raised:
            self.graph("security: {keystore: nowhere}\nprocesses:\n  - {name: a, command: [/bin/true]}\n")
        self.assertIn("no keystore at", str(raised.exception))
        self.assertIn("palpate security create-keystore nowhere", str(raised.exception))
        with self.assertRaises(ConfigError) as raised:  # an enclave needs the graph's security:
            self.graph("processes:\n  - {name: a, enclave: /a, command: [/bin/true]}\n")
        self.assertIn("an enclave needs the graph's 'security:'", str(raised.exception))

    # -- where things are ------------------------------------------------------
    def test_data_root_and_container_in_a_checkout(self):
        root = os.path.join(self.dir, "checkout")
        os.makedirs(os.path.join(root, "bringup"))
        self.assertEqual(locate.data_root(os.path.join(root, "bringup")), root)
        self.assertFalse(locate.is_install(root))
        installed = self.touch("checkout", "install", "palpate", "lib", "palpate", "palpate_container",
                               executable=True)
        built = self.touch("checkout", "build", "palpate", "components", "container", "palpate_container",
                           executable=True)
        self.assertEqual(locate.find_container(environ={}, root=root), installed)
        os.unlink(installed)
        self.assertEqual(locate.find_container(environ={}, root=root), built)
        os.chmod(built, 0o644)   # not executable: not a container
        with self.assertRaises(ConfigError) as raised:
            locate.find_container(environ={}, root=root)
        self.assertIn("tried %s, %s." % (installed, built), str(raised.exception))

    def test_data_root_and_container_in_an_install(self):
        share = os.path.join(self.dir, "prefix", "share", "palpate")
        os.makedirs(os.path.join(share, "bringup"))
        self.assertEqual(locate.data_root(os.path.join(share, "bringup")), share)
        self.assertTrue(locate.is_install(share))
        # A checkout-like install/ under share/palpate is not looked at.
        self.touch("prefix", "share", "palpate", "install", "palpate", "lib", "palpate", "palpate_container",
                   executable=True)
        with self.assertRaises(ConfigError) as raised:
            locate.find_container(environ={}, root=share)
        expected = os.path.join(self.dir, "prefix", "lib", "palpate", "palpate_container")
        self.assertIn("tried %s." % expected, str(raised.exception))
        self.touch("prefix", "lib", "palpate", "palpate_container", executable=True)
        self.assertEqual(locate.find_container(environ={}, root=share), expected)
        # --container and $PALPATE_CONTAINER come first.
        other = self.touch("other_container", executable=True)
        self.assertEqual(locate.find_container(other, environ={}, root=share), other)
        self.assertEqual(locate.find_container(environ={"PALPATE_CONTAINER": other}, root=share), other)

    def test_relative_paths_resolve_against_the_working_directory_then_the_data_root(self):
        root, cwd = os.path.join(self.dir, "root"), os.path.join(self.dir, "cwd")
        in_root = self.touch("root", "config", "qos.yaml")
        self.touch("root", "config", "only_in_root.yaml")
        in_cwd = self.touch("cwd", "config", "qos.yaml")
        self.assertEqual(locate.resolve_path("config/qos.yaml", root=root, cwd=cwd)[0], in_cwd)
        self.assertEqual(locate.resolve_path("config/only_in_root.yaml", root=root, cwd=cwd)[0],
                         os.path.join(root, "config", "only_in_root.yaml"))
        self.assertEqual(locate.resolve_path(in_root, root=root, cwd=cwd)[0], in_root)
        missing, tried = locate.resolve_path("config/none.yaml", root=root, cwd=cwd)
        self.assertEqual(tried, [os.path.join(cwd, "config", "none.yaml"), os.path.join(root, "config", "none.yaml")])
        text = "qos_file: config/qos.yaml\nprocesses:\n  - name: a\n    command: [/bin/true]\n"
        self.assertEqual(self.graph(text, cwd=cwd, root=root)["qos"], in_cwd)
        os.unlink(in_cwd)
        self.assertEqual(self.graph(text, cwd=cwd, root=root)["qos"], in_root)
        os.unlink(in_root)
        with self.assertRaises(ConfigError) as raised:
            self.graph(text, cwd=cwd, root=root)
        self.assertIn("qos_file: file not found: %s nor %s" % (os.path.join(cwd, "config", "qos.yaml"), in_root),
                      str(raised.exception))

    def test_installed_copy_runs_on_its_own(self):
        # bringup/ copied to PREFIX/share/palpate/bringup, a container in PREFIX/lib/palpate, the
        # QoS file in PREFIX/share/palpate/config: run from a directory that holds none of them.
        share = os.path.join(self.dir, "prefix", "share", "palpate")
        shutil.copytree(os.path.join(REPO, "bringup", "palpate_launch"), os.path.join(share, "bringup", "palpate_launch"),
                        ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy2(LAUNCH, os.path.join(share, "bringup", "launch"))
        qos = self.touch("prefix", "share", "palpate", "config", "qos.yaml", text="{}\n")
        out = os.path.join(self.dir, "argv.json")
        self.touch("prefix", "lib", "palpate", "palpate_container", executable=True,
                   text="#!%s\nimport json, sys\njson.dump(sys.argv[1:], open(%r, 'w'))\n" % (PYTHON, out))
        graph = self.touch("elsewhere", "g.yaml", text="qos_file: config/qos.yaml\nprocesses:\n"
                           "  - name: p\n    components: [{type: T, name: n}]\n")
        env = {k: v for k, v in os.environ.items() if not k.startswith("PALPATE_")}
        r = subprocess.run([os.path.join(share, "bringup", "launch"), "g.yaml"], cwd=os.path.dirname(graph),
                           env=env, capture_output=True, text=True, timeout=20)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        argv = json.loads(read(out))
        self.assertEqual(argv[0], "--spec")
        self.assertEqual(argv[2:], ["--backend", "fastdds", "--domain", "0", "--qos", qos])

    # -- the schema and the spec -------------------------------------------------
    def test_component_schema(self):
        base = "processes:\n  - name: a\n    components:\n      - {type: T, name: n%s}\n"
        for title, extra, expected in (
                ("unknown component key", ", colour: red", "processes[0].components[0].colour"),
                ("remap not a mapping", ", remap: [a]", "processes[0].components[0].remap"),
                ("remap to a non-string", ", remap: {a: [b]}", "processes[0].components[0].remap"),
                ("parameters not a mapping", ", parameters: 3", "processes[0].components[0].parameters")):
            with self.subTest(title):
                with self.assertRaises(ConfigError) as raised:
                    self.graph(base % extra)
                self.assertIn(expected, str(raised.exception))
        with self.assertRaises(ConfigError) as raised:
            self.graph("processes:\n  - name: a\n    qos_overrides: {/t: loop}\n    command: [/bin/true]\n")
        self.assertIn("processes[0].qos_overrides", str(raised.exception))

    def test_process_spec_is_the_resolved_part_of_one_process(self):
        g = self.graph("""\
            processes:
              - name: a
                qos_overrides: {/x: loop}
                components:
                  - {type: palpate::A, name: a1, parameters: {k: [1, 2.5]}, remap: {out: /x}}
                  - {type: palpate::B, name: b1, parameters: {}}
              - name: b
                components: [{type: palpate::C, name: c1}]
              - name: c
                command: [/bin/true]
            """)
        self.assertEqual(graph_mod.process_spec(g, "a"), {
            "process": "a",
            "components": [{"type": "palpate::A", "name": "a1", "parameters": {"k": [1, 2.5]}, "remap": {"out": "/x"}},
                           {"type": "palpate::B", "name": "b1"}],
            "qos_overrides": {"/x": "loop"}})
        self.assertEqual(graph_mod.process_spec(g, "b"),
                         {"process": "b", "components": [{"type": "palpate::C", "name": "c1"}]})
        for name in ("c", "nope"):
            with self.assertRaises(ConfigError):
                graph_mod.process_spec(g, name)
        path = graph_mod.write_spec(g, "a", self.dir)
        with open(path) as f:
            self.assertEqual(yaml.safe_load(f), graph_mod.process_spec(g, "a"))
        self.assertEqual(set(graph_mod.process_spec(g, "a")), set(graph_mod.SPEC_KEYS))

    def test_build_children(self):
        g = self.graph("domain: 9\nprocesses:\n  - name: a\n    backend: cyclonedds\n"
                       "    components: [{type: T, name: n}]\n  - name: b\n    env: {X: 1}\n"
                       "    command: [/bin/echo, 2]\n")
        a, b = supervisor.build_children(g, "/c", {"a": "/tmp/s/a.yaml"}, environ={"HOME": "/h"})
        self.assertEqual(a.argv, ["/c", "--spec", "/tmp/s/a.yaml", "--backend", "cyclonedds", "--domain", "9"])
        self.assertEqual(b.argv, ["/bin/echo", "2"])
        self.assertEqual(b.env, {"HOME": "/h", "X": "1", "PALPATE_DDS_BACKEND": "fastdds",
                                 "PALPATE_DOMAIN_ID": "9", "PALPATE_PROCESS_NAME": "b"})

    def test_stop_timeouts_are_stated(self):
        self.assertIn("--sigkill-timeout", cli.parser().format_help())
        help_text = " ".join(cli.parser().epilog.split())
        self.assertIn("SIGINT, then SIGTERM after --sigterm-timeout seconds (default 5)", help_text)
        self.assertIn("then SIGKILL after a further --sigkill-timeout seconds (default 5)", help_text)
        for doc in (supervisor.__doc__, cli.__doc__):
            self.assertIn("SIGINT", doc)
            self.assertIn("5 s", doc)
        args = cli.parse_args(["g.yaml"])
        self.assertEqual((args.sigterm_timeout, args.sigkill_timeout), (5.0, 5.0))
        args = cli.parse_args(["g.yaml", "--sigterm-timeout", "0.5", "--sigkill-timeout", "2"])
        self.assertEqual((args.sigterm_timeout, args.sigkill_timeout), (0.5, 2.0))

    # -- the description and the docs --------------------------------------------
    def described(self):
        g = self.graph("""\
            processes:
              - name: src
                components: [{type: palpate::S, name: s}]
              - name: sink
                components: [{type: palpate::K, name: k}]
              - name: tool
                command: [/bin/sleep, 1]
            """)
        answers = {
            "src": ports("src", [("s", "palpate::S", [("js", "/a/js", "sensor_msgs/msg/JointState", "out", "loop"),
                                                      ("off", "", "std_msgs/msg/Empty", "in", "loop")])]),
            "sink": ports("sink", [("k", "palpate::K", [("in", "/a/js", "sensor_msgs/msg/JointState", "in",
                                                         "command_reliable"),
                                                        ("clutch", "/pedal", "sensor_msgs/msg/Joy", "in", "loop")])]),
        }
        return describe.join_ports("g.yaml", [(p, answers.get(p["name"])) for p in g["processes"]])

    def test_description_joins_ports_by_topic(self):
        d = self.described()
        self.assertEqual([t["topic"] for t in d["topics"]], ["/a/js", "/pedal", "/palpate/status"])
        js, pedal, status = d["topics"]
        self.assertEqual(js["producers"], ["src/s.js"])
        self.assertEqual(js["consumers"], ["sink/k.in"])
        self.assertEqual(js["ros_types"], ["sensor_msgs/msg/JointState"])
        self.assertEqual(js["qos"], [{"profile": "loop", "endpoints": ["src/s.js"]},
                                     {"profile": "command_reliable", "endpoints": ["sink/k.in"]}])
        self.assertEqual(pedal["producers"], [])
        self.assertEqual(status["producers"], ["src/container.status", "sink/container.status"])
        self.assertEqual(d["processes"][2], {"name": "tool", "kind": "command", "command": ["/bin/sleep", "1"]})

    def test_description_as_markdown(self):
        self.assertEqual(describe.markdown(self.described()), textwrap.dedent("""\
            | topic | ROS type | producers | consumers | QoS profile |
            |---|---|---|---|---|
            | `/a/js` | sensor_msgs/msg/JointState | `src/s.js` | `sink/k.in` | loop (`src/s.js`); command_reliable (`sink/k.in`) |
            | `/pedal` | sensor_msgs/msg/Joy | — | `sink/k.clutch` | loop |
            | `/palpate/status` | palpate_msgs/msg/ComponentStatus | `src/container.status`, `sink/container.status` | — | status |

            Command processes (their ports are unknown): `tool` (`/bin/sleep 1`).
            """))

    def test_docs_tables_are_regenerated_between_their_markers(self):
        text = ("# Doc\n\nbefore\n<!-- graph-table: bringup/a.yaml -->\n| old |\n<!-- end graph-table -->\n"
                "middle\n<!-- graph-table: bringup/b.yaml -->\n<!-- end graph-table -->\nafter\n")
        self.assertEqual(docs.tables(text), [("bringup/a.yaml", "| old |\n"), ("bringup/b.yaml", "")])
        new = docs.regenerate(text, lambda g: "| %s |\n" % g)
        self.assertEqual(new, text.replace("| old |\n", "| bringup/a.yaml |\n").replace(
            "b.yaml -->\n", "b.yaml -->\n| bringup/b.yaml |\n"))
        self.assertEqual(docs.regenerate(new, lambda g: "| %s |\n" % g), new)
        doc = self.touch("doc.md", text=text)
        self.assertEqual([d for d, _, _ in docs.stale([doc], lambda g: "| %s |\n" % g)], [doc])
        self.assertEqual(docs.update([doc], lambda g: "| %s |\n" % g), [doc])
        self.assertEqual(docs.stale([doc], lambda g: "| %s |\n" % g), [])

    def test_describe_on_the_command_line(self):
        answer = ports("p", [("n", "palpate::T", [("out", "/t", "std_msgs/msg/Empty", "out", "loop")])])
        argv_log = os.path.join(self.dir, "argv")
        fake = self.touch("fake_container", executable=True, text=(
            "#!%s\nimport sys\nopen(%r, 'a').write(' '.join(sys.argv[1:]) + '\\n')\nprint(%r)\n"
            % (PYTHON, argv_log, json.dumps(answer))))
        graph = self.touch("g.yaml", text="processes:\n  - name: p\n    backend: cyclonedds\n"
                           "    components: [{type: palpate::T, name: n}]\n")
        r = subprocess.run([LAUNCH, "--describe", graph, "--container", fake], capture_output=True, text=True,
                           timeout=20)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("| `/t` | std_msgs/msg/Empty | `p/n.out` | — | loop |", r.stdout)
        self.assertRegex(read(argv_log), r"^--spec \S+/p\.yaml --ports-json --backend cyclonedds\n$")
        r = subprocess.run([LAUNCH, "--describe", graph, "--container", fake, "--describe-format", "json"],
                           capture_output=True, text=True, timeout=20)
        self.assertEqual(json.loads(r.stdout)["topics"][0]["producers"], ["p/n.out"])


if __name__ == "__main__":
    unittest.main()

#!/usr/bin/python3
"""Tests for bringup/launch.

Run from the repository root:
    /usr/bin/python3 -m unittest tests/launcher/test_launcher.py -v
    /usr/bin/python3 tests/launcher/test_launcher.py

Only `command:` processes and a fake container script are used, so nothing
needs to be built.  Every process started by a test carries a marker variable
in its environment; after each test no process with that marker may be left.
"""

import json
import os
import signal
import stat
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
LAUNCH = os.path.join(REPO, "bringup", "launch")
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
            ("invalid name", "processes:\n  - name: 'bad name!'\n    %s\n" % ok_cmd,
             "processes[0].name"),
            ("duplicate name", "processes:\n  - name: a\n    %s\n  - name: a\n    %s\n"
             % (ok_cmd, ok_cmd), "processes[1].name"),
            ("duplicate YAML key", "processes:\n  - name: a\n    name: b\n    %s\n" % ok_cmd,
             "duplicate key"),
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
        script = ("n=$(cat %s 2>/dev/null || echo 0); n=$((n+1)); echo $n > %s; "
                  "echo run $n; [ $n -ge 3 ] && exit 0; exit 1") % (q(counter), q(counter))
        graph = self.write_graph(
            "processes:\n  - name: flaky\n    restart: on-failure\n"
            "    command: [\"/bin/sh\", \"-c\", %s]\n" % json.dumps(script))
        r = self.launch(graph)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(read(counter).strip(), "3")
        for expected in ("[flaky] run 1", "[flaky] run 2", "[flaky] run 3",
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

    def test_child_ignoring_sigint_is_killed(self):
        pidfile, proc = self.sleeper("stubborn", extra="trap '' INT;")
        graph = self.write_graph("processes:\n" + proc)
        r = self.launch(graph, "--duration", "0.3")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertGreaterEqual(r.elapsed, 0.3 + 4.5)   # waited for the grace period
        self.assertLess(r.elapsed, 0.3 + 6.5)
        self.assertIn("[launch] stubborn killed by signal 9 (SIGKILL)", r.stdout)
        self.assertNoProcesses(self.read_pids([pidfile]), r)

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
        self.assertEqual(first, {"PALPATE_DDS_BACKEND": "cyclonedds", "PALPATE_DOMAIN_ID": "7",
                                 "PALPATE_PROCESS_NAME": "first", "FOO": "bar"})
        self.assertEqual(second, {"PALPATE_DDS_BACKEND": "fastdds", "PALPATE_DOMAIN_ID": "7",
                                  "PALPATE_PROCESS_NAME": "second"})
        # --domain overrides the file, PALPATE_DDS_BACKEND is the default backend.
        r = self.launch(graph, "--domain", "42", env=self.env(PALPATE_DDS_BACKEND="cyclonedds"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        first = json.loads(read(self.path("first.json")))
        self.assertEqual(first["PALPATE_DOMAIN_ID"], "42")
        self.assertEqual(first["PALPATE_DDS_BACKEND"], "cyclonedds")

    def test_container_argv(self):
        out = self.path("container-argv.json")
        fake = self.write_exe(self.path("fake_container"), textwrap.dedent("""\
            #!%s
            import json, os, sys
            json.dump({"argv": sys.argv[1:],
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
                components:
                  - type: palpate::JointStateSource
                    name: mtm_source
                    parameters: {rate_hz: 1000}
            """
        graph = self.write_graph(text % ("qos_file: " + qos))
        r = self.launch(graph, "--container", fake)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = json.loads(read(out))
        self.assertEqual(got["argv"], ["--graph", os.path.abspath(graph), "--process", "source",
                                       "--backend", "cyclonedds", "--domain", "7", "--qos", qos])
        self.assertEqual(got["env"], {"PALPATE_DDS_BACKEND": "cyclonedds", "PALPATE_DOMAIN_ID": "7",
                                      "PALPATE_PROCESS_NAME": "source"})
        os.unlink(out)

        # Without a qos_file there is no --qos; PALPATE_CONTAINER is honoured.
        graph = self.write_graph(text % "", name="noqos.yaml")
        r = self.launch(graph, "--domain", "3", env=self.env(PALPATE_CONTAINER=fake))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        got = json.loads(read(out))
        self.assertEqual(got["argv"], ["--graph", os.path.abspath(graph), "--process", "source",
                                       "--backend", "cyclonedds", "--domain", "3"])


if __name__ == "__main__":
    unittest.main()

#!/usr/bin/python3
"""DDS-Security on the closed loop (issue 14): only the console may command the arm.

The closed loop runs secured on Fast DDS (tools/closed_loop_graph.py --secure, permissions
from its ports by `palpate security create-permissions`). An observer with the graph's
/palpate/monitor enclave echoes /MTMR/measured_js the whole time. Then six outsiders on the
same domain try, one after the other, to read /MTMR/measured_js and /palpate/contact and to
command the arm on /MTMR/servo_jf with a marked effort (0.777, 0.555, 0.333 N·m):
  - none:     no identity at all (an unsecured palpate process);
  - none_cyclone: the same on Cyclone DDS (it learns it is refused another way: no identity
              token in Cyclone's discovery data, but the secured palpate participants' property);
  - otherca:  an identity and permissions (granting everything) from another keystore's CA,
              under a name of the graph (/palpate/control);
  - noperm:   a valid identity of the graph's CA whose permissions grant none of these topics;
  - expired:  a valid identity of the graph's CA whose certificate expired 8 days ago, run
              under faketime 9 days back so that its own checks pass and it really tries;
  - forged:   a valid identity of the graph's CA with permissions granting everything, signed
              by another CA (its own permissions CA).
Each receives 0 samples, its writer is matched by no reader (or cannot be created: noperm),
and the arm's measured effort never shows the mark, while the measured_js rate stays at least
0.9 of its rate before they came. The unsecured ones are told why they hear nothing. Then the
same command from the graph's own /palpate/control identity does show in the measured effort:
the check above can fail.

Also: bad key material stops a container at start-up with the file and the reason; Enforce
refuses a missing enclave, Permissive runs unsecured and says so; the vendor pairs secured
(Fast DDS and Cyclone DDS each with itself deliver; across vendors, one of the two ways
round a pair of identities fails its handshake in these versions: "Failed to convert octet
sequence to ASN1 integer", reference.md — the test fails when that changes, so the docs can).

usage: test_security.py CONTAINER CLI
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from run_folder import stop_group  # noqa: E402

CONTAINER = CLI = None
DOMAIN = 100          # the secured loop
PAIRS_DOMAIN = 101    # the vendor pairs
MARK = [0.777, 0.555, 0.333, 0.0, 0.0, 0.0, 0.0]
ATTEMPT_S = 6


def read(path):
    with open(path) as f:
        return f.read()


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


def secure_env(keystore, enclave, domain, backend="fastdds", strategy="Enforce"):
    env = dict(os.environ, PALPATE_DOMAIN_ID=str(domain), PALPATE_DDS_BACKEND=backend)
    if keystore:
        env.update(ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY=strategy,
                   ROS_SECURITY_KEYSTORE=keystore, ROS_SECURITY_ENCLAVE_OVERRIDE=enclave)
    return env


def samples(text):
    """[(stamp_s, effort list)] of echoed JointStates."""
    out = []
    for block in text.split("---"):
        sec = re.search(r"^    sec: (\d+)", block, re.M)
        nsec = re.search(r"^    nanosec: (\d+)", block, re.M)
        eff = re.search(r"^effort: \[(.*)\]", block, re.M)
        if sec and nsec and eff:
            out.append((int(sec.group(1)) + int(nsec.group(1)) * 1e-9,
                        [float(x) for x in eff.group(1).split(",") if x.strip()]))
    return out


def marked(effort):
    return len(effort) >= 3 and all(abs(effort[i] - MARK[i]) < 1e-6 for i in range(3))


def rate_hz(stamps, t0, t1):
    return sum(1 for t in stamps if t0 <= t < t1) / (t1 - t0)


def palpate(args, env, timeout=60, prefix=()):
    return subprocess.run(list(prefix) + [CLI] + args, env=env, capture_output=True, text=True, timeout=timeout)


class SecuredLoop(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="palpate_security_")
        cls.ks = os.path.join(cls.tmp, "keystore")
        other = os.path.join(cls.tmp, "other")
        # The graph's CA dates from 30 days ago, as a deployed one would: the expired outsider
        # below runs 9 days back, and a CA not valid yet would fail its own checks first.
        subprocess.run(["faketime", "-f", "-30d", CLI, "security", "create-keystore", cls.ks], check=True,
                       capture_output=True)
        subprocess.run([CLI, "security", "create-keystore", other], check=True, capture_output=True)
        graph = os.path.join(cls.tmp, "graph.yaml")
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "tools", "closed_loop_graph.py"), "--backend", "fastdds",
                        "--secure", cls.ks, "--domain", str(DOMAIN), "--out", graph], check=True)
        made = subprocess.run([CLI, "security", "create-permissions", cls.ks, graph, "--container", CONTAINER],
                              capture_output=True, text=True)
        assert made.returncode == 0, made.stderr
        cls.permissions_report = made.stdout
        sec = lambda *a: subprocess.run([CLI, "security"] + list(a), check=True, capture_output=True)  # noqa: E731
        everything = ["--publish", "/MTMR/servo_jf", "--subscribe", "/MTMR/measured_js", "/palpate/contact"]
        sec("grant", other, "/palpate/control", *everything)                 # otherca
        sec("grant", cls.ks, "/outsider/noperm", "--subscribe", "/outsider/nothing")
        sec("create-enclave", cls.ks, "/outsider/expired", "--start-days", "-10", "--days", "2")
        sec("grant", cls.ks, "/outsider/expired", *everything)
        sec("grant", cls.ks, "/outsider/forged", "--subscribe", "/outsider/nothing")
        sec("grant", other, "/outsider/forged", *everything)
        forged = os.path.join(cls.ks, "enclaves", "outsider", "forged")
        for f in ("permissions.p7s", "permissions.xml", "permissions_ca.cert.pem", "governance.p7s"):
            shutil.copy(os.path.join(other, "enclaves", "outsider", "forged", f), os.path.join(forged, f))
        cls.outsiders = [("none", None, None, ()),
                         ("none_cyclone", None, None, ()),
                         ("otherca", other, "/palpate/control", ()),
                         ("noperm", cls.ks, "/outsider/noperm", ()),
                         ("expired", cls.ks, "/outsider/expired", ("faketime", "-f", "-9d")),
                         ("forged", cls.ks, "/outsider/forged", ())]

        cls.launcher = subprocess.Popen([os.path.join(ROOT, "bringup", "launch"), graph, "--container", CONTAINER],
                                        stdout=open(os.path.join(cls.tmp, "launch.log"), "w"),
                                        stderr=subprocess.STDOUT, start_new_session=True)
        observer_env = secure_env(cls.ks, "/palpate/monitor", DOMAIN)
        cls.results = {}
        try:
            deadline = time.time() + 60
            while time.time() < deadline:  # the secured loop is up when the observer hears the arm
                r = palpate(["topic", "echo", "/MTMR/measured_js", "sensor_msgs/msg/JointState", "-n", "5",
                             "--duration", "3"], observer_env)
                if len(samples(r.stdout)) == 5:
                    break
            else:
                raise AssertionError("the secured loop never came up: " + read(os.path.join(cls.tmp, "launch.log"))[-3000:])
            total_s = 4 + len(cls.outsiders) * (ATTEMPT_S + 1) + 5 + 5
            cls.observer_log = os.path.join(cls.tmp, "observer.yaml")
            observer = subprocess.Popen([CLI, "topic", "echo", "/MTMR/measured_js", "sensor_msgs/msg/JointState",
                                         "--duration", str(total_s)], env=observer_env,
                                        stdout=open(cls.observer_log, "w"), stderr=subprocess.DEVNULL)
            time.sleep(4)
            cls.t_attack = time.time()
            mark = "{effort: [%s]}" % ", ".join(str(x) for x in MARK)
            for name, ks, enclave, prefix in cls.outsiders:
                env = secure_env(ks, enclave, DOMAIN, backend="cyclonedds" if name == "none_cyclone" else "fastdds")
                env["FAKETIME_DONT_FAKE_MONOTONIC"] = "1"
                procs = [subprocess.Popen(list(prefix) + [CLI] + args, env=env, stdout=subprocess.PIPE,
                                          stderr=subprocess.PIPE, text=True)
                         for args in (["topic", "pub", "/MTMR/servo_jf", "sensor_msgs/msg/JointState", mark, "--qos-profile", "loop", "-r", "200",
                                       "--duration", str(ATTEMPT_S)],
                                      ["topic", "echo", "/MTMR/measured_js", "sensor_msgs/msg/JointState",
                                       "--duration", str(ATTEMPT_S)],
                                      ["topic", "echo", "/palpate/contact", "palpate_msgs/msg/ContactState",
                                       "--duration", str(ATTEMPT_S)])]
                cls.results[name] = [(p.wait(timeout=60),) + p.communicate() for p in procs]
                time.sleep(1)
            cls.t_control = time.time()
            # The positive control: the graph's own controller identity commands the arm.
            cls.control = palpate(["topic", "pub", "/MTMR/servo_jf", "sensor_msgs/msg/JointState", mark, "--qos-profile", "loop", "-r", "500",
                                   "--duration", "5"], secure_env(cls.ks, "/palpate/control", DOMAIN))
            cls.t_end = time.time()
            observer.wait(timeout=total_s + 30)
            cls.observed = samples(read(cls.observer_log))
        finally:
            stop_group(cls.launcher)

    def grant(self, enclave):
        xml = read(os.path.join(self.ks, "enclaves", "palpate", enclave, "permissions.xml"))
        topics = lambda kind: set(re.findall(r"<topic>(.*?)</topic>", (re.findall(  # noqa: E731
            r"<%s>(.*?)</%s>" % (kind, kind), xml, re.S) or [""])[0]))
        return topics("publish"), topics("subscribe")

    def test_permissions_follow_the_ports(self):
        # From the components' ports as designed (docs/slave_side.md, master_side.md), by hand:
        # mtm_sim writes the arm's state, its hand's force and the container status, and reads
        # the effort and position commands; mtm_control writes the command and the wrench it
        # renders. Exactly these: a grant any wider fails.
        status = "rt/palpate/status"
        self.assertEqual(self.grant("mtm"), ({"rt/MTMR/measured_js", "rt/MTMR/measured_cp", "rt/MTMR/sim/hand_wrench",
                                              status}, {"rt/MTMR/servo_jf", "rt/MTMR/servo_jp"}))
        self.assertEqual(self.grant("control"), ({"rt/MTMR/servo_jf", "rt/palpate/haptic_wrench", status},
                                                 {"rt/MTMR/measured_js", "rt/palpate/contact"}))
        for process in ("teleop", "psm", "collision"):
            self.assertNotIn("rt/MTMR/servo_jf", self.grant(process)[0], process)
        publish, subscribe = self.grant("monitor")  # an observer: reads, writes nothing
        self.assertEqual(publish, set())
        self.assertIn("rt/palpate/contact", subscribe)

    def test_outsiders_receive_nothing(self):
        for name, (pub, echo_js, echo_contact) in self.results.items():
            with self.subTest(outsider=name):
                for echo in (echo_js, echo_contact):
                    if name == "noperm":  # its own participant refuses to make the reader
                        self.assertNotEqual(echo[0], 0)
                        self.assertIn("not in the permissions of enclave /outsider/noperm", echo[2])
                    else:  # it ran, subscribed, and heard nothing
                        self.assertEqual(echo[0], 0, echo[2])
                self.assertEqual(samples(echo_js[1]), [], "%s read the arm's state" % name)
                self.assertNotIn("in_contact", echo_contact[1], "%s read the contact" % name)

    def test_outsiders_inject_no_command(self):
        attack = [e for t, e in self.observed if self.t_attack <= t < self.t_control]
        self.assertGreater(len(attack), 1000)
        self.assertEqual(sum(marked(e) for e in attack), 0, "an outsider's command reached the arm")
        for name, (pub, _, _) in self.results.items():
            with self.subTest(outsider=name):
                if name == "noperm":  # its own participant refuses to make the writer
                    self.assertNotEqual(pub[0], 0)
                    self.assertIn("not in the permissions of enclave /outsider/noperm", pub[2])
                else:
                    self.assertRegex(pub[1], r"to 0 reader\(s\)", pub[1] + pub[2])

    def test_the_graphs_own_controller_can_command_it(self):
        # Without this the check above could not fail: the mark does reach the arm from an
        # identity the permissions allow.
        self.assertEqual(self.control.returncode, 0, self.control.stderr)
        # (its writer uses the loop's QoS profile, as mtm_control does, and so do the outsiders':
        # what keeps them out is security, not an incompatible QoS)
        self.assertRegex(self.control.stdout, r"to 1 reader\(s\)")
        shown = [e for t, e in self.observed if self.t_control <= t <= self.t_end + 0.5 and marked(e)]
        self.assertGreater(len(shown), 10)

    def test_the_loop_keeps_its_rate(self):
        stamps = [t for t, _ in self.observed]
        before = rate_hz(stamps, self.t_attack - 3.5, self.t_attack - 0.5)
        self.assertGreater(before, 300)
        for i, (name, _, _, _) in enumerate(self.outsiders):
            t0 = self.t_attack + i * (ATTEMPT_S + 1)
            with self.subTest(outsider=name):
                self.assertGreater(rate_hz(stamps, t0 + 0.5, t0 + ATTEMPT_S - 0.5), 0.9 * before)

    def test_the_unsecured_outsiders_are_told_why(self):
        for name in ("none", "none_cyclone"):
            with self.subTest(outsider=name):
                err = self.results[name][1][2]
                self.assertIn("requires DDS-Security authentication (DDS:Auth:PKI-DH:1.0)", err)
                self.assertIn("this participant is unsecured", err)


class KeyMaterial(unittest.TestCase):
    """Nothing starts half-secured: a bad file is a start-up error naming it."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="palpate_keys_")
        cls.ks = os.path.join(cls.tmp, "ks")
        subprocess.run([CLI, "security", "create-keystore", cls.ks], check=True, capture_output=True)
        subprocess.run([CLI, "security", "grant", cls.ks, "/palpate/source", "--publish", "*"], check=True,
                       capture_output=True)

    def start(self, env):
        return subprocess.run([CONTAINER, "--component", "palpate::JointStateSource", "--duration", "2"], env=env,
                              capture_output=True, text=True, timeout=60)

    def test_a_failed_signature_stops_the_container(self):
        enclave = os.path.join(self.ks, "enclaves", "palpate", "source")
        p7s = os.path.join(enclave, "permissions.p7s")
        good = read(p7s)
        try:
            write(p7s, good.replace("<topic>*</topic>", "<topic>?</topic>"))
            r = self.start(secure_env(self.ks, "/palpate/source", 102))
            self.assertNotEqual(r.returncode, 0)
            self.assertIn(p7s + ": its signature does not verify against", r.stderr)
        finally:
            write(p7s, good)
        r = self.start(secure_env(self.ks, "/palpate/source", 102))
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_enforce_refuses_a_missing_enclave_and_permissive_says_it_runs_unsecured(self):
        r = self.start(secure_env(self.ks, "/palpate/nobody", 102))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("ROS_SECURITY_STRATEGY=Enforce", r.stderr)
        self.assertIn("enclave /palpate/nobody: no directory", r.stderr)
        r = self.start(secure_env(self.ks, "/palpate/nobody", 102, strategy="Permissive"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("running UNSECURED", r.stderr)

    def test_a_wrong_password_is_named(self):
        env = dict(os.environ, KEY_PW="right")
        subprocess.run([CLI, "security", "create-enclave", self.ks, "/palpate/locked", "--key-password-env", "KEY_PW"],
                       check=True, capture_output=True, env=env)
        subprocess.run([CLI, "security", "grant", self.ks, "/palpate/locked", "--publish", "*"], check=True,
                       capture_output=True)
        env = secure_env(self.ks, "/palpate/locked", 102)
        env["PALPATE_SECURITY_KEY_PASSWORD"] = "wrong"
        r = self.start(env)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("locked/key.pem: the password does not open the key", r.stderr)
        env["PALPATE_SECURITY_KEY_PASSWORD"] = "right"
        r = self.start(env)
        self.assertEqual(r.returncode, 0, r.stderr)


class VendorPairs(unittest.TestCase):
    """Which vendor mix works secured: every pair, both ways round one pair of identities."""

    def test_pairs(self):
        tmp = tempfile.mkdtemp(prefix="palpate_pairs_")
        ks = os.path.join(tmp, "ks")
        subprocess.run([CLI, "security", "create-keystore", ks], check=True, capture_output=True)
        subprocess.run([CLI, "security", "grant", ks, "/pair/a", "--publish", "/pair/x"], check=True, capture_output=True)
        subprocess.run([CLI, "security", "grant", ks, "/pair/b", "--subscribe", "/pair/x"], check=True, capture_output=True)
        got = {}
        for writer in ("fastdds", "cyclonedds"):
            for reader in ("fastdds", "cyclonedds"):
                domain = PAIRS_DOMAIN
                pub = subprocess.Popen([CLI, "topic", "pub", "/pair/x", "sensor_msgs/msg/Joy", "{buttons: [7]}", "-r", "20",
                                        "--duration", "7"], env=secure_env(ks, "/pair/a", domain, writer),
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                echo = palpate(["topic", "echo", "/pair/x", "sensor_msgs/msg/Joy", "--duration", "5"],
                               secure_env(ks, "/pair/b", domain, reader))
                out, err = pub.communicate(timeout=30)
                got[(writer, reader)] = (echo.stdout.count("buttons: [7]"), echo.stderr + err)
        print("secured pairs (samples in 5 s):", {k: v[0] for k, v in got.items()})
        self.assertGreater(got[("fastdds", "fastdds")][0], 20)
        self.assertGreater(got[("cyclonedds", "cyclonedds")][0], 20)
        cross = [got[("fastdds", "cyclonedds")], got[("cyclonedds", "fastdds")]]
        failed = [c for c in cross if c[0] == 0]
        self.assertEqual(len(failed), 1, "expected one way round to fail, as in reference.md: %r" % cross)
        self.assertIn("Failed to convert octet sequence to ASN1 integer", failed[0][1])
        self.assertGreater(max(c[0] for c in cross), 20)
        shutil.rmtree(tmp)


if __name__ == "__main__":
    CONTAINER, CLI = sys.argv[1], sys.argv[2]
    unittest.main(argv=sys.argv[:1], verbosity=2)

#!/usr/bin/env python3
"""The install stands on its own: a copy of install/ in a temporary directory runs the
closed-loop graph while the checkout's data (config/, scene_meshes/) and the original
install are out of reach.

"Out of reach" without disturbing tests running beside this one: the copy runs in a mount
namespace of its own (unshare -m) in which empty tmpfs mounts cover the checkout's config/
and scene_meshes/ and the original install prefix. DDS stays on loopback, domain 77.

Usage: test_relocated_install.py INSTALL_PREFIX CHECKOUT
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

PREFIX = os.path.realpath(sys.argv[1]) if len(sys.argv) > 1 else ""
CHECKOUT = os.path.realpath(sys.argv[2]) if len(sys.argv) > 2 else ""
DOMAIN = 77


class RelocatedInstall(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="palpate_relocated_")
        self.copy = os.path.join(self.tmp, "opt", "palpate")
        shutil.copytree(PREFIX, self.copy, symlinks=True)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_hidden(self, script, timeout):
        """Runs a shell script with the checkout's data and the original install hidden."""
        hide = " && ".join("mount -t tmpfs palpate_hidden %s" % d for d in
                           (os.path.join(CHECKOUT, "config"), os.path.join(CHECKOUT, "scene_meshes"), PREFIX))
        full = "set -e; %s; %s" % (hide, script)
        return subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", full],
                              capture_output=True, text=True, timeout=timeout, cwd=self.tmp,
                              env=dict(os.environ, PALPATE_DOMAIN_ID=str(DOMAIN)))

    def test_copied_install_runs_the_closed_loop(self):
        launch = os.path.join(self.copy, "share", "palpate", "bringup", "launch")
        graph = os.path.join(self.copy, "share", "palpate", "bringup", "closed_loop.yaml")
        cli = os.path.join(self.copy, "bin", "palpate")
        script = (
            # The checkout's data is really gone in here.
            "test ! -e %(checkout)s/config/qos.yaml; test ! -e %(prefix)s/lib;"
            # Nothing of the copy points back at the build or the checkout.
            "! grep -rlF %(checkout)s %(copy)s/lib %(copy)s/bin;"
            "%(launch)s %(graph)s --domain %(domain)d --duration 14 > launch.log 2>&1 & pid=$!;"
            "sleep 6;"
            "%(cli)s topic hz /palpate/contact --domain %(domain)d --duration 4 --wait 1 > hz.log 2>&1 || true;"
            "wait $pid; echo launcher exit $?;"
            "cat hz.log; cat launch.log"
        ) % {"checkout": CHECKOUT, "prefix": PREFIX, "copy": self.copy, "launch": launch, "graph": graph,
             "domain": DOMAIN, "cli": cli}
        r = self.run_hidden(script, timeout=120)
        out = r.stdout + r.stderr
        self.assertEqual(r.returncode, 0, out[-4000:])
        self.assertIn("launcher exit 0", out, out[-4000:])
        rates = [float(x) for x in re.findall(r"/palpate/contact: rate ([0-9.]+) Hz", out)]
        self.assertTrue(rates, "no contact rate measured:\n" + out[-4000:])
        # The closed loop runs at 1 kHz; on 2 shared cores accept anything from 500 Hz.
        self.assertGreater(max(rates), 500, out[-4000:])
        self.assertNotIn("error", "\n".join(l for l in out.splitlines() if "palpate_container" in l).lower(),
                         out[-4000:])


if __name__ == "__main__":
    if not PREFIX or not CHECKOUT:
        sys.exit("usage: test_relocated_install.py INSTALL_PREFIX CHECKOUT")
    unittest.main(argv=sys.argv[:1], verbosity=2)

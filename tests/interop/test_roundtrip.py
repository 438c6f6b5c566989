#!/usr/bin/python3
"""Every IDL type round-trips unchanged between separate processes for the four vendor
pairs Fast→Fast, Cyclone→Cyclone, Fast→Cyclone, Cyclone→Fast, over loopback DDS."""
import os
import subprocess
import sys
import unittest

PEER = None
BASE_DOMAIN = 40  # this test's domains: 40..43


class RoundTrip(unittest.TestCase):
    def run_pair(self, pub_backend, sub_backend, domain, seed):
        prefix = f"/rt{os.getpid()}_{domain}"
        pub = subprocess.Popen([PEER, "pub", pub_backend, str(domain), prefix, str(seed), "60"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            sub = subprocess.run([PEER, "sub", sub_backend, str(domain), prefix, str(seed), "30"],
                                 capture_output=True, text=True, timeout=60)
        finally:
            pub.terminate()
            out, _ = pub.communicate(timeout=30)
        self.assertEqual(pub.returncode, 0, f"publisher failed: {out}")
        self.assertEqual(sub.returncode, 0, f"{pub_backend}→{sub_backend}:\n{sub.stdout}{sub.stderr}")
        self.assertIn("verified", sub.stdout)

    def test_fast_to_fast(self):
        self.run_pair("fastdds", "fastdds", BASE_DOMAIN + 0, 11)

    def test_cyclone_to_cyclone(self):
        self.run_pair("cyclonedds", "cyclonedds", BASE_DOMAIN + 1, 12)

    def test_fast_to_cyclone(self):
        self.run_pair("fastdds", "cyclonedds", BASE_DOMAIN + 2, 13)

    def test_cyclone_to_fast(self):
        self.run_pair("cyclonedds", "fastdds", BASE_DOMAIN + 3, 14)


if __name__ == "__main__":
    PEER = sys.argv.pop(1)
    unittest.main(verbosity=2)

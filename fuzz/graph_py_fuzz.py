#!/usr/bin/env python3
"""A mutation fuzzer for the launcher's graph-file reader, bringup/palpate_launch/graph.py
(Python: libFuzzer cannot run it). It mutates seed graph files — bytes (flip, insert, delete,
splice) and YAML values (swap a scalar for another type, a deep nest, an alias, a huge number,
a NUL) — and calls load_graph on each, then process_spec and dump_spec for every process of a
graph that loads, as bringup/launch does before it starts the containers.

Allowed: palpate_launch.errors.ConfigError. A finding is any other exception, or one call that
takes longer than --slow seconds; the input is saved in ARTIFACTS/crash-<sha1> and the run
exits 1. Deterministic for a given --seed. No coverage feedback: it is a blind mutator, cheap
enough to run beside the libFuzzer targets (docs/fuzzing.md says what it does not reach).

    graph_py_fuzz.py --runs N | --time S  --artifacts DIR  [--seed K] INPUT...
    INPUT: seed files, directories of seeds, or (with --replay) inputs to run once each.
"""

import argparse
import hashlib
import os
import random
import sys
import tempfile
import time
import traceback

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bringup"))

from palpate_launch import graph  # noqa: E402
from palpate_launch.errors import ConfigError  # noqa: E402

# Values a mutation puts where a scalar was: every YAML type, and the edges of each.
REPLACEMENTS = [
    b"~", b"null", b"true", b"no", b"0", b"-1", b"233", b"1e400", b"-.inf", b".nan", b"0x10",
    b"99999999999999999999999999", b"''", b'"\\0"', b"[]", b"{}", b"[a, [b, [c]]]",
    b"{a: 1, b: [2]}", b"!!binary aGk=", b"!!set {a, b}", b"&x [1]", b"*x", b"<<: {a: 1}",
    b"/palpate/a", b"palpate::Collision", b"never", b"on-failure", b"cyclonedds", b"\"\\x00\"",
    b"? [k]\n  : v", b"[" * 60 + b"]" * 60, b"- " * 40 + b"x",
]
TOKENS = [b"domain", b"qos_file", b"security", b"processes", b"name", b"backend", b"restart",
          b"max_restarts", b"nice", b"realtime", b"priority", b"lock_memory", b"cpus", b"components",
          b"command", b"env", b"qos_overrides", b"enclave", b"keystore", b"observers", b"type",
          b"parameters", b"remap", b":", b"- ", b"\n", b"  ", b"{", b"}", b"[", b"]", b",", b"&a ", b"*a",
          b"!!str ", b"!!int ", b"!!map ", b"#", b"\t", b"\x00", b"\xff", b"%YAML 1.1\n---\n", b"...\n"]


def mutate(data, rng, seeds):
    data = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(7)
        pos = rng.randint(0, len(data))
        if op == 0 and data:  # flip a bit
            i = rng.randrange(len(data))
            data[i] ^= 1 << rng.randrange(8)
        elif op == 1:  # insert a token
            data[pos:pos] = rng.choice(TOKENS)
        elif op == 2 and data:  # delete a span
            end = min(len(data), pos + rng.randint(1, 16))
            del data[pos:end]
        elif op == 3:  # replace the value after a ':' with another type
            colon = data.find(b":", pos)
            if colon >= 0:
                end = data.find(b"\n", colon)
                end = len(data) if end < 0 else end
                data[colon + 1:end] = b" " + rng.choice(REPLACEMENTS)
        elif op == 4 and seeds:  # splice in part of another seed
            other = rng.choice(seeds)
            a = rng.randint(0, len(other))
            data[pos:pos] = other[a:a + rng.randint(1, 200)]
        elif op == 5 and data:  # duplicate a line (duplicate keys, repeated processes)
            start = data.rfind(b"\n", 0, pos) + 1
            end = data.find(b"\n", pos)
            end = len(data) if end < 0 else end + 1
            data[end:end] = data[start:end]
        else:  # an alias bomb at the top
            data[0:0] = b"a: &a [x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a]\n" \
                        b"c: &c [*b, *b, *b, *b, *b, *b, *b, *b]\n"
    return bytes(data)


def run_one(data, path, slow_s):
    """Returns None, or the text of a finding."""
    with open(path, "wb") as f:
        f.write(data)
    t0 = time.monotonic()
    try:
        g = graph.load_graph(path, environ={}, root=ROOT, cwd=os.path.dirname(path))
        for p in g["processes"]:
            if "components" in p:
                graph.dump_spec(graph.process_spec(g, p["name"]))
    except ConfigError:
        pass
    except Exception:  # noqa: BLE001 — anything but ConfigError is what this looks for
        return traceback.format_exc()
    finally:
        elapsed = time.monotonic() - t0
    if elapsed > slow_s:
        return "load_graph took %.1f s (more than --slow %.1f s)" % (elapsed, slow_s)
    return None


def inputs_of(paths):
    files = []
    for p in paths:
        if os.path.isdir(p):
            files.extend(os.path.join(p, n) for n in sorted(os.listdir(p)))
        elif os.path.isfile(p):
            files.append(p)
    return files


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=0)
    ap.add_argument("--time", type=float, default=0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--slow", type=float, default=5.0)
    ap.add_argument("--artifacts", default=".")
    ap.add_argument("--replay", action="store_true", help="run each INPUT once, no mutation")
    ap.add_argument("inputs", nargs="+")
    a = ap.parse_args()
    files = inputs_of(a.inputs)
    seeds = [open(f, "rb").read() for f in files]
    if not seeds:
        sys.exit("graph_py_fuzz: no inputs in %s" % " ".join(a.inputs))
    rng = random.Random(a.seed)
    work = tempfile.mkdtemp(prefix="palpate_graph_fuzz.")
    path = os.path.join(work, "graph.yaml")
    t0 = time.monotonic()
    runs = 0
    try:
        todo = iter(seeds) if a.replay else None
        while True:
            if a.replay:
                data = next(todo, None)
                if data is None:
                    break
            else:
                if (a.runs and runs >= a.runs) or (a.time and time.monotonic() - t0 >= a.time):
                    break
                data = seeds[runs] if runs < len(seeds) else mutate(rng.choice(seeds), rng, seeds)
            runs += 1
            problem = run_one(data, path, a.slow)
            if problem:
                os.makedirs(a.artifacts, exist_ok=True)
                out = os.path.join(a.artifacts, "crash-" + hashlib.sha1(data).hexdigest())
                with open(out, "wb") as f:
                    f.write(data)
                print("==FINDING== %s\nTest unit written to %s" % (problem, out))
                print("stat::number_of_executed_units: %d" % runs)
                sys.exit(1)
    finally:
        for n in os.listdir(work):
            os.unlink(os.path.join(work, n))
        os.rmdir(work)
    elapsed = max(time.monotonic() - t0, 1e-9)
    print("stat::number_of_executed_units: %d" % runs)
    print("stat::average_exec_per_sec: %d" % (runs / elapsed))


if __name__ == "__main__":
    main()

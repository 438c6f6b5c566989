#!/usr/bin/python3
"""Rewrites the topic tables in docs/ from the graphs' declarations (or checks them).

usage: update_graph_docs.py [--check] [--container PATH] [DOC.md ...]

A table sits between `<!-- graph-table: GRAPH -->` and `<!-- end graph-table -->` (GRAPH
relative to the repository root); its rows are `bringup/launch --describe GRAPH`, i.e. the
ports the container reports for each process (palpate_container --spec ... --ports-json).
Without DOC arguments every docs/*.md is looked at. --check changes nothing and exits 1,
with a diff, if a table is not what the declarations say. The container is --container,
else $PALPATE_CONTAINER, else the built one (as bringup/launch finds it).
"""
import argparse
import difflib
import glob
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bringup"))
from palpate_launch import docs, locate  # noqa: E402
from palpate_launch.errors import ConfigError  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description="Rewrite (or --check) the generated topic tables in docs/.")
    parser.add_argument("docs", nargs="*", help="Markdown files (default: docs/*.md)")
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a table is stale")
    parser.add_argument("--container", metavar="PATH", help="container executable")
    args = parser.parse_args(argv)
    paths = args.docs or sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    try:
        table_for = docs.table_maker(locate.find_container(args.container, root=ROOT), root=ROOT)
        stale = docs.stale(paths, table_for)
    except ConfigError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    for doc, old, new in stale:
        rel = os.path.relpath(doc, ROOT)
        if args.check:
            sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), new.splitlines(True),
                                                       "%s (as committed)" % rel, "%s (from the declarations)" % rel))
        else:
            with open(doc, "w") as f:
                f.write(new)
            print("updated %s" % rel)
    if args.check and stale:
        print("\n%d document(s) disagree with the declarations; run tools/update_graph_docs.py" % len(stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""The topic tables in docs/ are what the components declare: each table between
`<!-- graph-table: GRAPH -->` markers equals bringup/launch --describe GRAPH, built from the
container's --ports-json of every process. A port renamed, added or given another QoS
profile in C++, or a graph file edited, fails here until tools/update_graph_docs.py is run.

usage: test_graph_docs.py CONTAINER
"""
import difflib
import glob
import os
import sys
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bringup"))
from palpate_launch import docs  # noqa: E402

CONTAINER = None


class GraphDocs(unittest.TestCase):
    def test_doc_tables_match_the_declarations(self):
        paths = sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
        graphs = {}
        for path in paths:
            with open(path) as f:
                for graph, _ in docs.tables(f.read()):
                    graphs.setdefault(os.path.relpath(path, ROOT), []).append(graph)
        self.assertIn("bringup/closed_loop.yaml", graphs.get("docs/slave_side.md", []), graphs)
        stale = docs.stale(paths, docs.table_maker(CONTAINER, root=ROOT))
        diff = "".join("".join(difflib.unified_diff(old.splitlines(True), new.splitlines(True),
                                                    os.path.relpath(doc, ROOT), "from the declarations"))
                       for doc, old, new in stale)
        self.assertFalse(stale, "doc tables disagree with the declarations (run tools/update_graph_docs.py):\n"
                         + diff)


if __name__ == "__main__":
    CONTAINER = sys.argv.pop(1)
    unittest.main(verbosity=2)

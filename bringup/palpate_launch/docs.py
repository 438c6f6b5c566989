"""The topic tables in docs/, generated from the graph's declarations.

A table lives between two marker comments; the first names its graph file, relative to
the data root:

    <!-- graph-table: bringup/closed_loop.yaml -->
    | topic | ROS type | producers | consumers | QoS profile |
    ...
    <!-- end graph-table -->

update() rewrites what is between the markers with describe.markdown() of that graph;
stale() says which tables differ, for a test that fails when a doc and the declarations
disagree.
"""

import os
import re

from . import describe, graph as graph_mod, locate

BLOCK_RE = re.compile(r"(<!-- graph-table: (?P<graph>\S+) -->\n)(?P<body>.*?)(<!-- end graph-table -->)",
                      re.S)


def tables(text):
    """[(graph file as written in the marker, current body)] of a document."""
    return [(m.group("graph"), m.group("body")) for m in BLOCK_RE.finditer(text)]


def regenerate(text, table_for):
    """`text` with every table's body replaced by table_for(graph file)."""
    return BLOCK_RE.sub(lambda m: m.group(1) + table_for(m.group("graph")) + m.group(4), text)


def table_maker(container, root=None):
    """table_for(graph file) for regenerate(): the graph's Markdown table, each graph
    described once."""
    root = locate.data_root() if root is None else root
    cache = {}

    def table_for(name):
        if name not in cache:
            g = graph_mod.load_graph(os.path.join(root, name), root=root, cwd=root)
            cache[name] = describe.markdown(describe.describe_graph(g, container, graph_path=name))
        return cache[name]
    return table_for


def stale(doc_paths, table_for):
    """[(doc, current text, regenerated text)] for every document whose tables differ."""
    out = []
    for doc in doc_paths:
        with open(doc) as f:
            text = f.read()
        if not tables(text):
            continue
        new = regenerate(text, table_for)
        if new != text:
            out.append((doc, text, new))
    return out


def update(doc_paths, table_for):
    """Rewrites the stale documents; returns their paths."""
    changed = []
    for doc, _, new in stale(doc_paths, table_for):
        with open(doc, "w") as f:
            f.write(new)
        changed.append(doc)
    return changed

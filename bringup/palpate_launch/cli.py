"""bringup/launch: start and supervise the processes of a palpate graph file.

    bringup/launch GRAPH.yaml [--domain N] [--backend fastdds|cyclonedds] [--duration S]
                              [--container PATH] [--sigterm-timeout S] [--sigkill-timeout S]
    bringup/launch GRAPH.yaml --check                  validate only
    bringup/launch GRAPH.yaml --print-spec PROCESS     the spec the container gets for PROCESS
    bringup/launch --describe GRAPH.yaml [--describe-format markdown|json]
                                                       the graph's topics; starts nothing

The graph file's schema is in palpate_launch.graph. Each components process runs
    CONTAINER --spec SPEC --backend B --domain N [--qos QOS]
with SPEC its resolved part, written to a temporary directory removed when the launcher
exits; a command process runs its command. Output is forwarded as "[NAME] line".

Stopping (after --duration, on SIGINT or SIGTERM, or when a child fails) sends SIGINT to
every child's process group, SIGTERM after --sigterm-timeout (default 5 s), SIGKILL after
a further --sigkill-timeout (default 5 s), as ROS 2 launch does; a second SIGINT or
SIGTERM to the launcher sends SIGKILL at once.

Exit status: 0 on a clean stop, 1 if a child failed (or ran out of restarts), 2 for an
invalid graph file or command line.
"""

import argparse
import sys
import tempfile

from . import describe, graph as graph_mod, locate, supervisor
from .errors import ConfigError


def _positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError("expected a number of seconds, got %r" % text)
    if not value > 0:
        raise argparse.ArgumentTypeError("must be greater than 0, got %r" % text)
    return value


def parser():
    p = argparse.ArgumentParser(
        prog="launch", description="Start and supervise the processes of a palpate graph file.",
        epilog="Stop sequence, to each child's process group: SIGINT, then SIGTERM after "
               "--sigterm-timeout seconds (default %g), then SIGKILL after a further "
               "--sigkill-timeout seconds (default %g); a second SIGINT/SIGTERM to the launcher "
               "sends SIGKILL at once. Relative paths in the graph file resolve against the working "
               "directory, else against the data root (%s). Exit status: 0 clean stop, 1 a child "
               "failed, 2 invalid graph file or command line."
               % (supervisor.DEFAULT_SIGTERM_TIMEOUT_S, supervisor.DEFAULT_SIGKILL_TIMEOUT_S,
                  locate.data_root()))
    p.add_argument("graph", help="graph file (YAML)")
    p.add_argument("--domain", type=int, help="DDS domain id (0..232); overrides the file")
    p.add_argument("--backend", choices=graph_mod.BACKENDS,
                   help="default DDS backend for processes that do not set one "
                        "(default: $PALPATE_DDS_BACKEND, else fastdds)")
    p.add_argument("--duration", type=_positive_float, metavar="SECONDS",
                   help="stop everything cleanly after this many seconds")
    p.add_argument("--container", metavar="PATH",
                   help="container executable (default: $PALPATE_CONTAINER, else the one beside "
                        "this launcher: %s)" % " or ".join(locate.default_containers(locate.data_root())))
    p.add_argument("--sigterm-timeout", type=_positive_float, metavar="SECONDS",
                   default=supervisor.DEFAULT_SIGTERM_TIMEOUT_S,
                   help="seconds from SIGINT to SIGTERM when stopping (default: %(default)g)")
    p.add_argument("--sigkill-timeout", type=_positive_float, metavar="SECONDS",
                   default=supervisor.DEFAULT_SIGKILL_TIMEOUT_S,
                   help="seconds from SIGTERM to SIGKILL when stopping (default: %(default)g)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="only validate the graph file")
    mode.add_argument("--print-spec", metavar="PROCESS",
                      help="print the spec (YAML) the container runs for PROCESS, start nothing")
    mode.add_argument("--describe", action="store_true",
                      help="print the graph's topics (type, producers, consumers, QoS profile) from "
                           "the container's declarations, start nothing")
    p.add_argument("--describe-format", choices=("markdown", "json"), default="markdown",
                   help="output of --describe (default: %(default)s)")
    return p


def parse_args(argv):
    return parser().parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        graph = graph_mod.load_graph(args.graph, cli_domain=args.domain, cli_backend=args.backend)
        if args.check:
            print("ok: %d processes" % len(graph["processes"]))
            return 0
        if args.print_spec:
            sys.stdout.write(graph_mod.dump_spec(graph_mod.process_spec(graph, args.print_spec)))
            return 0
        container = None
        components = [p["name"] for p in graph["processes"] if "components" in p]
        if components:
            container = locate.find_container(args.container)
        if args.describe:
            sys.stdout.write(describe.render(describe.describe_graph(graph, container, args.graph),
                                             args.describe_format))
            return 0
        with tempfile.TemporaryDirectory(prefix="palpate-launch-") as spec_dir:
            spec_files = {name: graph_mod.write_spec(graph, name, spec_dir) for name in components}
            children = supervisor.build_children(graph, container, spec_files)
            return supervisor.Launcher(children, duration=args.duration,
                                       sigterm_timeout=args.sigterm_timeout,
                                       sigkill_timeout=args.sigkill_timeout).run()
    except ConfigError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2

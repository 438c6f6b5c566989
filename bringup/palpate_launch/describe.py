"""The graph's topics, from what its components declare.

Nothing here knows a port: each components process's spec is handed to the container with
--ports-json, which configures (never activates) the components on an isolated domain and
prints every port as it would run — port, topic after remapping, DDS and ROS type,
direction, QoS profile after the process's overrides. This module joins those lists by
topic:

    {"graph": PATH,
     "topics": [{"topic", "ros_types", "dds_types", "producers", "consumers",
                 "qos": [{"profile", "endpoints"}]}],
     "processes": [{"name", "kind": "components" | "command", "command"?, "enclave"?}],
     "observers"?: [enclave, ...]}          (a secured graph's: enclaves that read every topic)

An endpoint is "process/component.port"; the container's own writer (/palpate/status) is
"process/container.status". A command process's ports are unknown: it is listed, not joined.
Topics are in the order the graph first declares them (component ports in process order,
then the containers' own ports).
"""

import json
import os
import subprocess
import tempfile

from . import graph as graph_mod
from .errors import ConfigError

CONTAINER_ENDPOINT = "container"
PORTS_TIMEOUT_S = 120


def ports_of_process(graph, name, container, spec_dir, environ=None):
    """The container's --ports-json output for one components process."""
    p = graph_mod.find_process(graph, name)
    spec = graph_mod.write_spec(graph, name, spec_dir)
    argv = [container, "--spec", spec, "--ports-json", "--backend", p["backend"]]
    if graph["qos"]:
        argv += ["--qos", graph["qos"]]
    env = dict(os.environ if environ is None else environ)
    env.update(p["env"])
    # Describing is how a secured graph's permissions are made: it runs unsecured.
    for k in [k for k in env if k.startswith("ROS_SECURITY_")]:
        del env[k]
    try:
        r = subprocess.run(argv, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                           env=env, timeout=PORTS_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise ConfigError("%s: process %r: %s --ports-json: %s" % (graph["graph"], name, container, e))
    if r.returncode != 0:
        raise ConfigError("%s: process %r: the container cannot describe it (exit %d): %s"
                          % (graph["graph"], name, r.returncode, r.stderr.strip()))
    try:
        return json.loads(r.stdout)
    except ValueError as e:
        raise ConfigError("%s: process %r: --ports-json printed no JSON (%s): %r"
                          % (graph["graph"], name, e, r.stdout[:200]))


def join_ports(graph_path, processes, security=None):
    """The description (module docstring) from [(process entry, --ports-json output or None)]."""
    topics = {}

    def add(process, owner, port):
        topic = port["topic"]
        if not topic:
            return
        t = topics.setdefault(topic, {"topic": topic, "ros_types": [], "dds_types": [],
                                      "producers": [], "consumers": [], "qos": []})
        for key, value in (("ros_types", port["ros_type"]), ("dds_types", port["type"])):
            if value not in t[key]:
                t[key].append(value)
        endpoint = "%s/%s.%s" % (process, owner, port["port"])
        t["producers" if port["direction"] == "out" else "consumers"].append(endpoint)
        for q in t["qos"]:
            if q["profile"] == port["qos"]:
                q["endpoints"].append(endpoint)
                break
        else:
            t["qos"].append({"profile": port["qos"], "endpoints": [endpoint]})

    for p, ports in processes:
        if ports is None:
            continue
        for c in ports["components"]:
            for port in c["ports"]:
                add(p["name"], c["name"], port)
    for p, ports in processes:
        if ports is not None:
            for port in ports.get("container_ports", []):
                add(p["name"], CONTAINER_ENDPOINT, port)

    listed = []
    for p, _ in processes:
        entry = {"name": p["name"], "kind": "components" if "components" in p else "command"}
        if "command" in p:
            entry["command"] = p["command"]
        if "enclave" in p:
            entry["enclave"] = p["enclave"]
        listed.append(entry)
    out = {"graph": graph_path, "topics": list(topics.values()), "processes": listed}
    if security is not None:
        out["observers"] = security["observers"]
    return out


def describe_graph(graph, container, graph_path=None, environ=None):
    """Ask the container for each components process's ports and join them by topic.
    `graph_path` is the name the description shows (default: the graph's absolute path)."""
    processes = []
    with tempfile.TemporaryDirectory(prefix="palpate-describe-") as spec_dir:
        for p in graph["processes"]:
            ports = None
            if "components" in p:
                ports = ports_of_process(graph, p["name"], container, spec_dir, environ)
            processes.append((p, ports))
    return join_ports(graph_path or graph["graph"], processes, graph.get("security"))


def _code(items):
    return ", ".join("`%s`" % i for i in items) if items else "—"


def _qos_cell(qos):
    if len(qos) == 1:
        return qos[0]["profile"]
    return "; ".join("%s (%s)" % (q["profile"], _code(q["endpoints"])) for q in qos)


def markdown(description):
    """The description as a Markdown table (and a line for command processes, if any)."""
    lines = ["| topic | ROS type | producers | consumers | QoS profile |",
             "|---|---|---|---|---|"]
    for t in description["topics"]:
        lines.append("| `%s` | %s | %s | %s | %s |" % (
            t["topic"], ", ".join(t["ros_types"]), _code(t["producers"]), _code(t["consumers"]),
            _qos_cell(t["qos"])))
    commands = [p for p in description["processes"] if p["kind"] == "command"]
    if commands:
        lines.append("")
        lines.append("Command processes (their ports are unknown): " + ", ".join(
            "`%s` (`%s`)" % (p["name"], " ".join(p["command"])) for p in commands) + ".")
    return "\n".join(lines) + "\n"


def render(description, fmt):
    if fmt == "json":
        return json.dumps(description, indent=2) + "\n"
    return markdown(description)

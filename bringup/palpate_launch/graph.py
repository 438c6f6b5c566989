"""The graph file: its schema (defined here and nowhere else), its validation, and the
resolved part of each process that a container runs.

    domain: 7                     # DDS domain id (0..232); --domain overrides
    qos_file: config/qos.yaml     # optional; see locate.resolve_path
    security:                     # optional: DDS-Security for every process (docs/security.md)
      keystore: keystore          #   made by `palpate security create-keystore` (a path)
      observers: [/palpate/monitor]   # optional: enclaves outside the graph that read all of it
    processes:
      - name: source              # unique, [A-Za-z0-9_-]+
        backend: fastdds          # fastdds | cyclonedds (optional)
        restart: on-failure       # never (default) | on-failure | always
        max_restarts: 5           # optional, default 5
        nice: 10                  # optional, 0..19: a lower CPU priority (the view, recorders)
        realtime:                 # optional, a components process on the loop (not with nice):
          priority: 40            #   SCHED_FIFO 1..98 for every thread (the vendor's included)
          lock_memory: true       #   optional, default true: mlockall
          cpus: [1]               #   optional: CPU affinity
        qos_overrides: {/topic: profile}   # optional, this process's endpoints only
        enclave: /palpate/source  # optional, with security: (default /palpate/<name>)
        components:
          - type: palpate::JointStateSource
            name: mtm_source
            parameters: {rate_hz: 1000}      # optional
            remap: {joint_states: /a/js}     # optional, port: topic
      - name: shell
        command: ["/bin/sh", "-c", "echo hi; sleep 30"]
        env: {FOO: bar}

A components process is handed to the container as its spec (process_spec), the only
form of the graph the container reads:

    process: source
    components: [{type: ..., name: ..., parameters: {...}, remap: {...}}]
    qos_overrides: {/topic: profile}

In a secured graph every process runs with ROS 2's security variables set (ROS_SECURITY_ENABLE,
ROS_SECURITY_STRATEGY=Enforce, ROS_SECURITY_KEYSTORE, ROS_SECURITY_ENCLAVE_OVERRIDE = its
enclave; its own env: may not set them): a palpate process whose enclave is missing or bad does
not start, none runs unsecured (a command process that is not a palpate program and does not
read these variables is not secured by them: create-permissions says so). Its
processes all use one vendor: secured Fast DDS <-> Cyclone DDS handshakes fail for some pairs of
identities in these versions (docs/security.md).

Errors are ConfigError("PATH: KEY: problem").
"""

import os
import re

import yaml

from . import locate
from .errors import ConfigError

BACKENDS = ("fastdds", "cyclonedds")
DEFAULT_BACKEND = "fastdds"
RESTART_POLICIES = ("never", "on-failure", "always")
DEFAULT_MAX_RESTARTS = 5
DOMAIN_MIN, DOMAIN_MAX = 0, 232

TOP_KEYS = ("domain", "qos_file", "security", "processes")
PROCESS_KEYS = ("name", "backend", "restart", "max_restarts", "nice", "realtime", "components",
                "command", "env", "qos_overrides", "enclave")
SECURITY_KEYS = ("keystore", "observers")
ENCLAVE_RE = re.compile(r"(/[A-Za-z0-9_]+)+\Z")
SECURED_DOMAIN_MAX = 230  # the governance's range: Cyclone DDS parses no domain id above 230
REALTIME_KEYS = ("priority", "lock_memory", "cpus")
COMPONENT_KEYS = ("type", "name", "parameters", "remap")
SPEC_KEYS = ("process", "components", "qos_overrides")
NAME_RE = re.compile(r"[A-Za-z0-9_-]+\Z")
ENV_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys in a mapping."""


def _construct_mapping(loader, node, deep=False):
    if not isinstance(node, yaml.MappingNode):  # a !!map tag on a scalar or a list
        raise yaml.constructor.ConstructorError(
            None, None, "expected a mapping node, but found %s" % node.id, node.start_mark)
    seen = {}
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            continue
        if key in seen:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping", node.start_mark,
                "found duplicate key %r" % (key,), key_node.start_mark)
        seen[key] = True
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


def check_domain(value, where):
    if not _is_int(value) or not DOMAIN_MIN <= value <= DOMAIN_MAX:
        raise ConfigError("%s: invalid domain id %r (expected an integer in %d..%d)"
                          % (where, value, DOMAIN_MIN, DOMAIN_MAX))
    return value


def check_backend(value, where):
    if value not in BACKENDS:
        raise ConfigError("%s: unknown backend %r (expected one of: %s)"
                          % (where, value, ", ".join(BACKENDS)))
    return value


def _env_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (str, int, float)):
        return str(value)
    return None


def _non_empty_string(value):
    return isinstance(value, str) and value.strip() != ""


def load_graph(path, cli_domain=None, cli_backend=None, environ=None, root=None, cwd=None):
    """Parse and validate a graph file.

    Returns {graph, domain, qos, processes: [{name, backend, restart, max_restarts, env,
    components + qos_overrides | command}]}, every path absolute. `root` and `cwd` (the
    data root and the working directory) are for tests; they default to the real ones.
    """
    environ = os.environ if environ is None else environ
    graph_path = os.path.abspath(path)

    def fail(key, message):
        raise ConfigError("%s: %s: %s" % (path, key, message))

    def string_map(value, key, what):
        if value is None:
            return {}
        if not isinstance(value, dict):
            fail(key, "expected a mapping of %s" % what)
        for k, v in value.items():
            if not _non_empty_string(k) or not _non_empty_string(v):
                fail(key, "expected a mapping of %s, got %r: %r" % (what, k, v))
        return dict(value)

    try:
        with open(graph_path, "rb") as f:
            text = f.read()
    except OSError as e:
        raise ConfigError("%s: cannot read graph file: %s" % (path, e.strerror or e))
    try:
        data = yaml.load(text, Loader=_StrictLoader)
    except yaml.YAMLError as e:
        detail = " ".join(str(e).split())
        raise ConfigError("%s: invalid YAML: %s" % (path, detail))
    except (ValueError, KeyError, AttributeError, RecursionError) as e:
        # PyYAML's safe constructors raise these for a value that does not match its explicit
        # tag (`!!int x`, `!!bool x`, `!!timestamp x`), and for nesting past Python's recursion limit.
        detail = " ".join(str(e).split())[:200]
        raise ConfigError("%s: invalid YAML: %s (%s)" % (path, type(e).__name__, detail))

    if data is None:
        fail("processes", "missing required key (the file is empty)")
    if not isinstance(data, dict):
        fail("<top level>", "expected a mapping with a 'processes' key, got %s"
             % type(data).__name__)
    for key in data:
        if key not in TOP_KEYS:
            fail(key, "unknown top-level key (allowed: %s)" % ", ".join(TOP_KEYS))

    # Domain: the command line overrides the file, but an invalid file value is still an error.
    domain = 0
    if "domain" in data:
        domain = check_domain(data["domain"], "%s: domain" % path)
    if cli_domain is not None:
        domain = check_domain(cli_domain, "--domain")

    qos = None
    if "qos_file" in data:
        q = data["qos_file"]
        if not _non_empty_string(q):
            fail("qos_file", "expected a file path, got %r" % (q,))
        qos, tried = locate.resolve_path(q, root=root, cwd=cwd)
        if not os.path.isfile(qos):
            fail("qos_file", "file not found: %s" % " nor ".join(tried))

    security = None
    if "security" in data:
        security = _security(data["security"], fail, root, cwd)
        if domain > SECURED_DOMAIN_MAX:
            fail("security", "a secured graph runs on domains 0..%d (the governance's range), not %d"
                 % (SECURED_DOMAIN_MAX, domain))

    if cli_backend is not None:
        default_backend = check_backend(cli_backend, "--backend")
    elif environ.get("PALPATE_DDS_BACKEND"):
        default_backend = check_backend(environ["PALPATE_DDS_BACKEND"],
                                        "environment variable PALPATE_DDS_BACKEND")
    else:
        default_backend = DEFAULT_BACKEND

    if "processes" not in data:
        fail("processes", "missing required key")
    procs = data["processes"]
    if not isinstance(procs, list) or not procs:
        fail("processes", "expected a non-empty list of processes")

    result = []
    first_index = {}
    for i, p in enumerate(procs):
        key = "processes[%d]" % i
        if not isinstance(p, dict):
            fail(key, "expected a mapping, got %s" % type(p).__name__)
        for k in p:
            if k not in PROCESS_KEYS:
                fail("%s.%s" % (key, k), "unknown process key (allowed: %s)" % ", ".join(PROCESS_KEYS))

        if "name" not in p:
            fail(key + ".name", "missing required key")
        name = p["name"]
        if not isinstance(name, str) or not NAME_RE.match(name):
            fail(key + ".name", "invalid process name %r (use only A-Z a-z 0-9 _ -)" % (name,))
        if name in first_index:
            fail(key + ".name", "duplicate process name %r (already used by processes[%d])"
                 % (name, first_index[name]))
        first_index[name] = i

        backend = default_backend
        if "backend" in p:
            backend = check_backend(p["backend"], "%s: %s.backend" % (path, key))

        restart = p.get("restart", "never")
        if restart not in RESTART_POLICIES:
            fail(key + ".restart", "invalid restart policy %r (expected one of: %s)"
                 % (restart, ", ".join(RESTART_POLICIES)))

        max_restarts = p.get("max_restarts", DEFAULT_MAX_RESTARTS)
        if not _is_int(max_restarts) or max_restarts < 0:
            fail(key + ".max_restarts", "expected a non-negative integer, got %r" % (max_restarts,))

        has_components, has_command = "components" in p, "command" in p
        if has_components and has_command:
            fail(key, "'components' and 'command' are mutually exclusive (process %r has both)" % name)
        if not has_components and not has_command:
            fail(key, "process %r needs either 'components' or 'command'" % name)

        nice = p.get("nice", 0)
        if not _is_int(nice) or not 0 <= nice <= 19:
            fail(key + ".nice", "expected an integer 0..19 (a lower CPU priority), got %r" % (nice,))

        entry = {"name": name, "backend": backend, "restart": restart,
                 "max_restarts": max_restarts, "nice": nice, "env": {}}
        if "enclave" in p:
            if security is None:
                fail(key + ".enclave", "an enclave needs the graph's 'security:' (keystore)")
            if not isinstance(p["enclave"], str) or not ENCLAVE_RE.match(p["enclave"]):
                fail(key + ".enclave", "expected an enclave path such as /palpate/mtm, got %r" % (p["enclave"],))
        if security is not None:
            entry["enclave"] = p.get("enclave", "/palpate/" + name.replace("-", "_"))
        if "realtime" in p:
            entry["realtime"] = _realtime(p["realtime"], key, name, fail, has_components, nice)

        if has_components:
            entry["components"] = _components(p["components"], key, name, fail, string_map)
            entry["qos_overrides"] = string_map(p.get("qos_overrides"), key + ".qos_overrides",
                                                "topic names to QoS profile names")
        else:
            if "qos_overrides" in p:
                fail(key + ".qos_overrides", "only a 'components' process has QoS overrides")
            entry["command"] = _command(p["command"], key, fail)

        if "env" in p:
            env = p["env"]
            if not isinstance(env, dict):
                fail(key + ".env", "expected a mapping of variable names to values")
            for k, v in env.items():
                if not isinstance(k, str) or not ENV_NAME_RE.match(k):
                    fail("%s.env" % key, "invalid environment variable name %r" % (k,))
                sv = _env_value(v)
                if sv is None:
                    fail("%s.env.%s" % (key, k), "expected a scalar value, got %r" % (v,))
                entry["env"][k] = sv

        result.append(entry)

    if security is not None:
        backends = sorted(set(p["backend"] for p in result))
        if len(backends) > 1:
            fail("security", "a secured graph runs on one DDS vendor, this one mixes %s: secured "
                 "Fast DDS <-> Cyclone DDS handshakes fail for some pairs of identities in these "
                 "versions (docs/security.md); set every process's backend to one of them"
                 % " and ".join(backends))
        for i, p in enumerate(result):  # processes may share an enclave, as ROS 2 nodes may
            for k in p["env"]:
                if k.startswith("ROS_SECURITY_"):
                    fail("processes[%d].env.%s" % (i, k), "a secured graph sets the security variables itself "
                         "(a process's own would let it run unsecured)")
            p["env"].update(security_env(security, p["enclave"]))

    return {"graph": graph_path, "domain": domain, "qos": qos, "security": security,
            "processes": result}


def security_env(security, enclave):
    """The environment a secured process runs with: ROS 2's (SROS2) security variables."""
    return {"ROS_SECURITY_ENABLE": "true", "ROS_SECURITY_STRATEGY": "Enforce",
            "ROS_SECURITY_KEYSTORE": security["keystore"], "ROS_SECURITY_ENCLAVE_OVERRIDE": enclave}


def _security(sec, fail, root, cwd):
    if not isinstance(sec, dict):
        fail("security", "expected a mapping {keystore: DIR, observers: [ENCLAVE, ...]}, got %r" % (sec,))
    for k in sec:
        if k not in SECURITY_KEYS:
            fail("security.%s" % k, "unknown key (allowed: %s)" % ", ".join(SECURITY_KEYS))
    ks = sec.get("keystore")
    if not _non_empty_string(ks):
        fail("security.keystore", "expected the keystore's directory (palpate security create-keystore DIR)")
    keystore, tried = locate.resolve_path(ks, root=root, cwd=cwd)
    if not os.path.isfile(os.path.join(keystore, "public", "ca.cert.pem")):
        fail("security.keystore", "no keystore at %s (make one: palpate security create-keystore %s, then "
             "palpate security create-permissions %s GRAPH)" % (" nor ".join(tried), ks, ks))
    observers = sec.get("observers", [])
    if not isinstance(observers, list) or not all(isinstance(o, str) and ENCLAVE_RE.match(o) for o in observers):
        fail("security.observers", "expected a list of enclave paths such as /palpate/monitor, got %r" % (observers,))
    return {"keystore": os.path.abspath(keystore), "observers": list(observers)}


def _realtime(rt, key, name, fail, has_components, nice):
    """A process's realtime: mapping, checked (the container applies it: framework/realtime.hpp)."""
    at = key + ".realtime"
    if not has_components:
        fail(at, "only a 'components' process runs real-time (process %r is a command)" % name)
    if nice:
        fail(at, "'realtime' and 'nice' exclude each other (a nice value means nothing under SCHED_FIFO)")
    if not isinstance(rt, dict):
        fail(at, "expected a mapping {priority: 1..98, lock_memory: bool, cpus: [..]}, got %r" % (rt,))
    for k in rt:
        if k not in REALTIME_KEYS:
            fail(at, "unknown key %r (expected %s)" % (k, ", ".join(REALTIME_KEYS)))
    priority = rt.get("priority")
    if not _is_int(priority) or not 1 <= priority <= 98:
        fail(at + ".priority", "expected an integer 1..98 (SCHED_FIFO), got %r" % (priority,))
    lock = rt.get("lock_memory", True)
    if not isinstance(lock, bool):
        fail(at + ".lock_memory", "expected true or false, got %r" % (lock,))
    cpus = rt.get("cpus", [])
    ncpu = os.cpu_count() or 1
    if not isinstance(cpus, list) or not all(_is_int(c) and 0 <= c < ncpu for c in cpus) or len(set(cpus)) != len(cpus):
        fail(at + ".cpus", "expected a list of distinct CPU numbers 0..%d (this machine has %d), got %r"
             % (ncpu - 1, ncpu, cpus))
    return {"priority": priority, "lock_memory": lock, "cpus": cpus}


def _components(comps, key, process, fail, string_map):
    if not isinstance(comps, list) or not comps:
        fail(key + ".components", "expected a non-empty list of components")
    seen = set()
    out = []
    for j, c in enumerate(comps):
        ckey = "%s.components[%d]" % (key, j)
        if not isinstance(c, dict):
            fail(ckey, "expected a mapping with 'type' and 'name'")
        for field in ("type", "name"):
            if field not in c:
                fail("%s.%s" % (ckey, field), "missing required key")
            if not _non_empty_string(c[field]):
                fail("%s.%s" % (ckey, field), "expected a non-empty string, got %r" % (c[field],))
        for k in c:
            if k not in COMPONENT_KEYS:
                fail("%s.%s" % (ckey, k), "unknown component key (allowed: %s)" % ", ".join(COMPONENT_KEYS))
        if c["name"] in seen:
            fail(ckey + ".name", "duplicate component name %r in process %r" % (c["name"], process))
        seen.add(c["name"])
        component = {"type": c["type"], "name": c["name"]}
        parameters = c.get("parameters")
        if not isinstance(parameters, (dict, type(None))):
            fail(ckey + ".parameters", "expected a mapping")
        if parameters:
            component["parameters"] = parameters
        remap = string_map(c.get("remap"), ckey + ".remap", "port names to topic names")
        if remap:
            component["remap"] = remap
        out.append(component)
    return out


def _command(cmd, key, fail):
    if isinstance(cmd, str):
        fail(key + ".command", "expected a list of strings, e.g. [\"/bin/sh\", \"-c\", %r]" % cmd)
    if not isinstance(cmd, list) or not cmd:
        fail(key + ".command", "expected a non-empty list of strings")
    argv = []
    for j, a in enumerate(cmd):
        if isinstance(a, bool) or not isinstance(a, (str, int, float)):
            fail("%s.command[%d]" % (key, j), "expected a string, got %r" % (a,))
        argv.append(str(a))
    if not argv[0]:
        fail(key + ".command[0]", "empty program name")
    return argv


def find_process(graph, name):
    for p in graph["processes"]:
        if p["name"] == name:
            return p
    raise ConfigError("%s: no process named %r (processes: %s)"
                      % (graph["graph"], name, ", ".join(p["name"] for p in graph["processes"])))


def process_spec(graph, name):
    """The spec the container runs for process `name` of a loaded graph (see the module
    docstring). Raises ConfigError if there is no such process or it runs a command."""
    p = find_process(graph, name)
    if "components" not in p:
        raise ConfigError("%s: process %r runs a command, not components" % (graph["graph"], name))
    spec = {"process": p["name"], "components": p["components"]}
    if p["qos_overrides"]:
        spec["qos_overrides"] = p["qos_overrides"]
    return spec


def dump_spec(spec):
    """A spec as the YAML text the container reads."""
    return yaml.safe_dump(spec, default_flow_style=None, sort_keys=False, allow_unicode=True)


def write_spec(graph, name, directory):
    """Writes process `name`'s spec to DIRECTORY/NAME.yaml; returns the file's path."""
    path = os.path.join(directory, name + ".yaml")
    with open(path, "w") as f:
        f.write(dump_spec(process_spec(graph, name)))
    return path

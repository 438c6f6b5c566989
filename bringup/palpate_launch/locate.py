"""Where the launcher's data and the container executable are.

The launcher lives in bringup/, either in a checkout or installed under
<prefix>/share/palpate/bringup/. Its data root is the directory that holds bringup/:

    checkout   ROOT/bringup/launch                  data root ROOT
               container: ROOT/install/palpate/lib/palpate/palpate_container,
                          else ROOT/build/palpate/components/container/palpate_container
    install    PREFIX/share/palpate/bringup/launch  data root PREFIX/share/palpate
               container: PREFIX/lib/palpate/palpate_container

A relative path in a graph file means what a user means by it: the file in the working
directory if there is one, else the one under the data root (config/qos.yaml is found
from anywhere).
"""

import os
import shutil

from .errors import ConfigError

CONTAINER_NAME = "palpate_container"
PACKAGE_DIR = os.path.dirname(os.path.realpath(__file__))
BRINGUP_DIR = os.path.dirname(PACKAGE_DIR)


def data_root(bringup_dir=BRINGUP_DIR):
    """The directory that holds bringup/: the checkout, or <prefix>/share/palpate."""
    return os.path.dirname(os.path.abspath(bringup_dir))


def is_install(root):
    """True when `root` is <prefix>/share/palpate rather than a checkout."""
    parent, name = os.path.split(os.path.abspath(root))
    return name == "palpate" and os.path.basename(parent) == "share"


def default_containers(root):
    """Where the container is looked for, in order, beside the data root `root`."""
    if is_install(root):
        prefix = os.path.dirname(os.path.dirname(os.path.abspath(root)))
        return [os.path.join(prefix, "lib", "palpate", CONTAINER_NAME)]
    return [os.path.join(root, "install", "palpate", "lib", "palpate", CONTAINER_NAME),
            os.path.join(root, "build", "palpate", "components", "container", CONTAINER_NAME)]


def _executable(path):
    return os.path.isfile(path) and os.access(path, os.X_OK)


def find_container(cli_container=None, environ=None, root=None):
    """The container executable: --container, else $PALPATE_CONTAINER, else the first of
    default_containers(root) that exists. Raises ConfigError naming what was tried."""
    environ = os.environ if environ is None else environ
    root = data_root() if root is None else root
    if cli_container:
        candidate, source = cli_container, "--container"
    elif environ.get("PALPATE_CONTAINER"):
        candidate, source = environ["PALPATE_CONTAINER"], "environment variable PALPATE_CONTAINER"
    else:
        tried = default_containers(root)
        for c in tried:
            if _executable(c):
                return c
        raise ConfigError(
            "no container executable found for the 'components' processes; tried %s. "
            "Build the project (colcon build), set PALPATE_CONTAINER or pass --container PATH."
            % ", ".join(tried))
    candidate = os.path.expanduser(candidate)
    if os.sep not in candidate:
        candidate = shutil.which(candidate) or candidate
    path = os.path.abspath(candidate)
    if not _executable(path):
        raise ConfigError("%s: container executable not found or not executable: %s" % (source, path))
    return path


def resolve_path(path, root=None, cwd=None):
    """A graph file's path: absolute (after ~) as it is; relative, against the working
    directory if it exists there, else against the data root. Returns (resolved, tried):
    `tried` lists every place looked at, for an error message when none exists."""
    root = data_root() if root is None else root
    cwd = os.getcwd() if cwd is None else cwd
    path = os.path.expanduser(path)
    if os.path.isabs(path):
        resolved = os.path.normpath(path)
        return resolved, [resolved]
    here = os.path.normpath(os.path.join(cwd, path))
    there = os.path.normpath(os.path.join(root, path))
    if os.path.exists(here):
        return here, [here]
    return there, [here, there] if here != there else [there]

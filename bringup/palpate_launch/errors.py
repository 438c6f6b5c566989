"""The one error a user can fix by editing a file or a command line."""


class ConfigError(Exception):
    """A problem with the graph file or the command line (exit status 2)."""

"""File helpers, as PDDLStream's `utils`."""

import os

INF = float("inf")


def read(filename):
    """The text of a file."""
    with open(filename, "r") as f:
        return f.read()


def write(filename, string):
    """Writes a file."""
    with open(filename, "w") as f:
        f.write(string)


def get_file_path(file, rel_path):
    """`rel_path` relative to the folder of the module file `file` (`__file__`)."""
    return os.path.join(os.path.dirname(os.path.abspath(file)), rel_path)

"""Shared helpers: the Rust examples' PDDL files, read as a PDDLStream user would."""

import os

from cocotamp.pddlstream.utils import read

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "crates",
                        "stream-examples", "pddl")


def example_files(name):
    """The domain and stream file of Rust example `name`."""
    folder = os.path.join(EXAMPLES, name)
    return read(os.path.join(folder, "domain.pddl")), read(os.path.join(folder, "stream.pddl"))

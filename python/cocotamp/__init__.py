"""cocotamp: task and motion planning under partial observability.

`cocotamp.pddlstream` mirrors PDDLStream's modules, so that a PDDLStream script
changes only its imports (`pddlstream.` becomes `cocotamp.pddlstream.`); the planner
underneath is cocotamp's, in Rust.
"""

from ._cocotamp import __version__

__all__ = ["__version__"]

"""Abstraction layers for hierarchical planning, as PDDLStream's `ABSTRIPSLayer`."""

from collections import namedtuple

ABSTRIPSLayer = namedtuple("ABSTRIPSLayer", ["pos_pre", "neg_pre", "pos_eff", "horizon"])
ABSTRIPSLayer.__new__.__defaults__ = ((), (), (), float("inf"))

"""Per-function options, as PDDLStream's `FunctionInfo`."""


class FunctionInfo:
    """Options of one cost function or predicate (accepted for compatibility)."""

    def __init__(self, opt_fn=None, eager=False, verbose=True, p_success=None, overhead=None, **kwargs):
        self.opt_fn = opt_fn
        self.eager = eager
        self.verbose = verbose
        self.p_success = p_success
        self.overhead = overhead
        self.options = kwargs


class PredicateInfo(FunctionInfo):
    """Options of one external predicate."""

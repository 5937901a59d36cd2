"""Per-stream options, as PDDLStream's `StreamInfo`."""


class StreamInfo:
    """Options of one stream. cocotamp uses `eager` (evaluate every instance as soon
    as its inputs exist); the others are accepted and kept for compatibility."""

    def __init__(self, opt_gen_fn=None, negate=False, simultaneous=False, verbose=True,
                 eager=False, p_success=None, overhead=None, debug=False, **kwargs):
        self.opt_gen_fn = opt_gen_fn
        self.negate = negate
        self.simultaneous = simultaneous
        self.verbose = verbose
        self.eager = eager
        self.p_success = p_success
        self.overhead = overhead
        self.debug = debug
        self.options = kwargs


class PartialInputs:
    """PDDLStream's optimistic-output generator option (accepted; cocotamp makes its
    optimistic objects itself)."""

    def __init__(self, inputs="", unique=False, test=None):
        self.inputs = inputs
        self.unique = unique
        self.test = test


def WildOutput(values=(), facts=()):
    """A generator's output with extra certified facts (not supported by cocotamp:
    only the values are used)."""
    return values

"""Stream adapters: each turns a user's function into a *list generator function*,
which the planner calls with the input values and which returns an iterator whose
items are lists of output tuples (PDDLStream's semantics of each adapter)."""

import itertools


class ListGenFn:
    """A list generator function (what the planner calls)."""

    def __init__(self, fn, name):
        self.fn = fn
        self.name = name

    def __call__(self, *inputs, **kwargs):
        # kwargs: `fluents=[...]` for a stream with `:fluents`, as PDDLStream passes it.
        return iter(self.fn(*inputs, **kwargs))

    def __repr__(self):
        return "{}({!r})".format(self.name, getattr(self.fn, "__name__", self.fn))


def from_list_gen_fn(list_gen_fn):
    """Each item the generator yields is a list of output tuples."""
    return ListGenFn(lambda *inputs, **kw: (list(batch or []) for batch in list_gen_fn(*inputs, **kw)),
                     "from_list_gen_fn")


def from_gen_fn(gen_fn):
    """Each item the generator yields is one output tuple (or None: nothing this time)."""
    def batches(*inputs, **kw):
        for outputs in gen_fn(*inputs, **kw):
            yield [] if outputs is None else [tuple(outputs)]
    return ListGenFn(batches, "from_gen_fn")


def from_gen(gen):
    """Output tuples from a generator that takes no inputs."""
    return from_gen_fn(lambda *inputs, **kw: gen)


def from_sampler(sampler, max_attempts=None):
    """A new output tuple from `sampler(*inputs)` at every call, without end."""
    def batches(*inputs, **kw):
        while True:
            outputs = sampler(*inputs, **kw)
            yield [] if outputs is None else [tuple(outputs)]
    return ListGenFn(batches, "from_sampler")


def from_list_fn(list_fn):
    """One call: `list_fn(*inputs)` is the list of output tuples (None: none)."""
    return ListGenFn(lambda *inputs, **kw: iter([list(list_fn(*inputs, **kw) or [])]), "from_list_fn")


def from_fn(fn):
    """One call: `fn(*inputs)` is the output tuple, or None when there is none."""
    def batches(*inputs, **kw):
        outputs = fn(*inputs, **kw)
        return iter([[] if outputs is None else [tuple(outputs)]])
    return ListGenFn(batches, "from_fn")


def from_test(test):
    """A stream without outputs that certifies its facts when `test(*inputs)`."""
    return ListGenFn(lambda *inputs, **kw: iter([[()] if test(*inputs, **kw) else []]), "from_test")


def negate_test(test):
    """The negation of a test function."""
    return lambda *args, **kwargs: not test(*args, **kwargs)


def universe_test(*args, **kwargs):
    """A test that always holds."""
    return True


def empty_test(*args, **kwargs):
    """A test that never holds."""
    return False


def fn_from_constant(constant):
    """A function (a cost, say) that always returns `constant`."""
    return lambda *args, **kwargs: constant


def empty_gen():
    """A generator that yields nothing."""
    return iter([])


def outputs_from_boolean(boolean):
    """`()` (one empty output tuple) when true, else None."""
    return tuple() if boolean else None


def take(iterable, n=None):
    """The first `n` items (all when None)."""
    return iterable if n is None else itertools.islice(iterable, n)

"""The CoCo-TAMP agent: households and episodes as Python objects.

    >>> from cocotamp import agent
    >>> house = agent.household("4/8", seed=3, setup="paper")
    >>> record = agent.episode("4/8", seed=3, method="oracle", setup="paper")
    >>> record["result"]["success"], record["result"]["replans"]

Records are those of a study's `episodes.jsonl` (`record["result"]` holds success,
replans, planning and execution time, every step and the track). Methods that ask a
language model use the embedded default unless `model` (a GGUF path) or `server`
(an OpenAI-compatible URL) is given; `offline=True` replays cached answers only.
"""

import json

from . import _cocotamp


def methods():
    """The method names `episode` accepts."""
    return _cocotamp.methods()


def household(layout="6/12", seed=0, setup="paper"):
    """The household of `layout` ('R/S', as the paper names them) and `seed` in
    `setup` ('paper' or 'realistic'), as a dict."""
    return json.loads(_cocotamp.household_json(layout, seed, setup))


def episode(layout="6/12", seed=0, method="baseline", setup="paper", episode_seed=None,
            max_replans=None, overrides=None, model=None, server=None, offline=False):
    """One episode of `method` in the household of (`layout`, `seed`), as its record.
    `overrides` changes episode parameters by their names in the records, values in
    TOML syntax: `{"belief.detect_cost_base": "10"}`."""
    text = _cocotamp.episode_json(layout, seed, method, setup, episode_seed, max_replans,
                                  {k: str(v) for k, v in (overrides or {}).items()},
                                  model, server, offline)
    return json.loads(text)

"""Type stubs of the extension module."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

__version__: str

def solve(
    domain: str,
    stream: str,
    init: Sequence[Tuple[Any, ...]],
    goal: Tuple[Any, ...],
    constants: Dict[str, Any],
    stream_map: Dict[str, Callable[..., Any]],
    algorithm: str = "adaptive",
    max_time: float = 60.0,
    success_cost: float = float("inf"),
    max_complexity: int = 20,
    initial_complexity: int = 0,
    hierarchy: Sequence[Sequence[str]] = (),
    eager: Sequence[str] = (),
    verbose: bool = False,
    unit_costs: bool = False,
) -> Tuple[Optional[List[Tuple[str, Tuple[Any, ...]]]], float, Dict[str, Any]]: ...
def household_json(layout: str = "6/12", seed: int = 0, setup: str = "paper") -> str: ...
def episode_json(
    layout: str = "6/12",
    seed: int = 0,
    method: str = "baseline",
    setup: str = "paper",
    episode_seed: Optional[int] = None,
    max_replans: Optional[int] = None,
    overrides: Dict[str, str] = ...,
    model: Optional[str] = None,
    server: Optional[str] = None,
    offline: bool = False,
) -> str: ...
def methods() -> List[str]: ...

"""Type stubs of :mod:`quadl1` (see ``_quadl1.pyi`` for the native functions)."""

from typing import Any, Sequence
from os import PathLike

import pyarrow

from ._quadl1 import (
    COLUMNS as COLUMNS,
    CONTROLLERS as CONTROLLERS,
    L1_DEFAULTS as L1_DEFAULTS,
    PRESETS as PRESETS,
    __version__ as __version__,
    design as design,
    run as run,
    threshold as threshold,
    Controller,
    Preset,
    Swap,
)

__all__: list[str]

def run_table(
    controller: Controller = "lqri",
    scenario: Preset | None = None,
    *,
    rotor: int = 1,
    delta: float = 0.4,
    at: float = 1.0,
    from_: float = 1.0,
    to: float = 3.0,
    duration: float = 20.0,
    swaps: Sequence[Swap] | None = None,
    delay_ticks: int = 0,
    scenario_file: str | PathLike[str] | None = None,
    l1_k: float = ...,
    l1_gamma: float = ...,
    l1_eta2m: str = ...,
    l1_adaptation: str = ...,
    l1_discretisation: str = ...,
    l1_delta_min: float = ...,
    l1_sigma2_max: float = ...,
) -> pyarrow.Table:
    """:func:`run` with ``as_arrow=True``: the plant log as a ``pyarrow.Table``."""

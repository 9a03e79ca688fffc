"""The one conversion of results, configurations and manifests into plain JSON types.

Two uses need two answers for values JSON has no type for:

* results and configurations (``reproducible=False``, the default): NaN and infinities become
  ``None`` (JSON has no NaN), paths their text, anything else is left for ``json`` to refuse;
* dataset manifests and episode files (``reproducible=True``), whose bytes must be the same from run
  to run: floats are kept as they are and any other object is replaced by its type's name, because a
  ``repr`` may carry a memory address.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(value: Any, *, reproducible: bool = False) -> Any:
    """``value`` with numpy scalars and arrays, tuples and dict keys turned into JSON types (see the module)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v, reproducible=reproducible) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v, reproducible=reproducible) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist(), reproducible=reproducible)
    if isinstance(value, np.generic):
        return value.item() if reproducible else to_jsonable(value.item())
    if reproducible:
        if isinstance(value, (str, int, float, bool)) or value is None:
            return value
        return f"<{type(value).__name__}>"
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value

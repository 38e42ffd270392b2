"""JSON-safe values: JSON has no NaN or infinity, and `json.dumps` would write `NaN` / `Infinity`,
which JSON readers refuse. Every writer of JSON in the product (records, stores, recordings, the
server's messages) passes its values through `finite_json` first."""

from __future__ import annotations

import math
from typing import Any


def finite_json(value: Any) -> Any:
    """`value` (dicts, lists, tuples, numbers) with NaN and infinities replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_json(v) for v in value]
    return value

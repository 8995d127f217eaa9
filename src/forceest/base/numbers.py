"""How a number is printed, once for the report, the claims and the book: never "-0.000", a missing value as "—".
"""

from __future__ import annotations

import math

MISSING = "—"


def _missing(x) -> bool:
    return x is None or (isinstance(x, float) and math.isnan(x))


def fixed(x, digits: int = 3) -> str:
    """``x`` to ``digits`` decimals; a value that rounds to zero prints as 0 (no "-0.000")."""
    if _missing(x):
        return MISSING
    v = round(float(x), digits)
    return f"{(0.0 if v == 0 else v):.{digits}f}"


def ratio(x, digits: int = 2) -> str:
    """A ratio as ``1.23×``; "—" where there is none."""
    return MISSING if _missing(x) else f"{fixed(x, digits)}×"


def zero_if_rounds_to_zero(x, digits: int):
    """A float that prints as ±0 at ``digits`` decimals becomes 0.0 (tables formatted elsewhere); others pass."""
    return 0.0 if isinstance(x, float) and not math.isnan(x) and round(x, digits) == 0 else x

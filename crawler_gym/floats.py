"""NumPy's results for single Python floats, for the env's hot path.

A step handles a few dozen numbers; a NumPy call on a small array costs about a microsecond where
the float arithmetic costs tens of nanoseconds. These functions give bit for bit what the NumPy
calls they replace give (``tests/test_floats.py`` compares them), so that the env's episodes stay
the same.
"""

from __future__ import annotations


def clip(value: float, low: float, high: float) -> float:
    """``np.clip(value, low, high)`` with scalar bounds: a NaN stays NaN and a value equal to a bound
    is kept (-0.0 at a 0.0 bound stays -0.0), as NumPy's clip gives (it tests the bounds, not the value)."""
    value = low if low > value else value
    return high if high < value else value

"""The float helpers of the env's hot path give NumPy's results bit for bit."""

from __future__ import annotations

import math

import numpy as np

from crawler_gym.floats import clip

SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 1e-300, -1e-300, math.inf, -math.inf, math.nan]


def _bits(value: float) -> str:
    return "nan" if math.isnan(value) else float(value).hex()


def test_clip_is_numpys_clip_with_scalar_bounds() -> None:
    rng = np.random.default_rng(0)
    values = [*SPECIAL, *rng.normal(0.0, 2.0, 2000).tolist()]
    bounds = [(-1.0, 1.0), (0.0, 1.0), (-0.0, 1.0), (-1.0, 0.0), (-1.0, -0.0), (-math.pi / 2, math.pi / 3)]
    for low, high in bounds:
        expected = np.clip(np.array(values), low, high)  # the array path
        for value, want in zip(values, expected.tolist()):
            assert _bits(clip(value, low, high)) == _bits(want) == _bits(float(np.clip(value, low, high)))
    assert _bits(clip(-0.0, 0.0, 1.0)) == "-0x0.0p+0"  # a value equal to a bound is kept, as NumPy keeps it

"""Variants of the reference controller that the controller guide measures, as ``crawler-gym eval`` factories.

``crawler-gym eval --policy crawler_gym.control.variants:geometric_margin_1 --suite standard``
scores the geometric controller with a one-cell expansion margin (see
:class:`crawler_gym.control.GeometricController`, "Where h_F puts an edge"): chosen on the
validation suite (``--suite validation``, beside ``geometric_margin_half`` and plain ``geometric``),
reported on the test suite beside the paper's layer.
"""

from __future__ import annotations

from typing import Any

from crawler_gym.control import make_policy


def geometric_margin_1(env: Any) -> Any:
    """The geometric controller with ``expansion_margin_cells=1`` (h_F never under-expands an edge)."""
    return make_policy("geometric", env, expansion_margin_cells=1.0)


def geometric_margin_half(env: Any) -> Any:
    """The geometric controller with ``expansion_margin_cells=0.5`` (each cell read as a column)."""
    return make_policy("geometric", env, expansion_margin_cells=0.5)

"""Variants of the reference controller that the controller guide measures, as ``crawler-gym eval`` factories.

``crawler-gym eval --policy crawler_gym.control.variants:geometric_margin_1 --suite standard``
scores the geometric controller with a one-cell expansion margin (see
:class:`crawler_gym.control.GeometricController`, "Where h_F puts an edge"): chosen on the
validation suite (``--suite validation``, beside ``geometric_margin_half`` and plain ``geometric``),
reported on the test suite beside the paper's layer.

``geometric_paper_walls`` is the controller without its wall clearance rule: the paper's flipper rule
alone beside walls (the controller guide, "Corridors", compares the two).

The paper study's diagnoses (the project's reproduction of the paper) score the first version's
readings of the paper and two flipper mechanisms: :func:`geometric_horizon_0_30`,
:func:`geometric_joint_plane`, :func:`geometric_level_roll` and :func:`fixed_raised`.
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


def geometric_horizon_0_30(env: Any) -> Any:
    """The controller with the first version's 0.3 s look-ahead (a ``module:factory`` policy spec)."""
    return make_policy("geometric", env, horizon_s=0.3)


def geometric_joint_plane(env: Any) -> Any:
    """The controller with its skeleton on the joint's plane (the first version's reading of eq. (5))."""
    return make_policy("geometric", env, skeleton_plane="joint")


def fixed_raised(env: Any) -> Any:
    """All four flippers held fully raised: the most compact the robot can be (corridor diagnosis)."""
    spec = make_policy("fixed", env).spec
    return make_policy("fixed", env, angle_deg=spec.flipper_max_deg)


def geometric_level_roll(env: Any) -> Any:
    """The controller with its target roll held at 0 (a mechanism test, not the paper's method)."""
    return make_policy("geometric", env, level_roll=True)


def geometric_paper_walls(env: Any) -> Any:
    """The geometric controller without the wall clearance rule (``wall_clearance_m=None``): the paper's rule alone."""
    return make_policy("geometric", env, wall_clearance_m=None)

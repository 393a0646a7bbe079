"""A cost-aware score: success discounted by what it cost, with constants from the robot's physics, not the results.

Each episode scores ``success x energy_factor x attitude_factor``, then the score is the mean over
families of each family's mean (each family once, as the headline):

* ``energy_factor = 1 / (1 + CoT / COT_SCALE)``, with ``CoT = energy_j_per_m / (m g)`` the flipper
  drives' dimensionless cost of transport (``m`` the robot's total mass, :class:`RobotSpec`).
  ``COT_SCALE = 1``: flippers that spend, per metre driven, the work of lifting the whole robot by
  a metre (of climbing a wall as long as the course) halve the episode's score. It is the energy
  unit the robot's weight gives, chosen before looking at any result.
* ``attitude_factor = max(0, 1 - tilt / TIP_OVER_DEG)``, with ``tilt`` the larger of the episode's
  max |roll| and max |pitch| beyond the terrain, and ``TIP_OVER_DEG`` the env's tip-over
  termination tilt (:class:`TerminationParams`): an attitude at the tip-over limit scores what a
  tip-over scores, 0.

A failure scores 0, as in BARN's and CARLA's scores. Nothing is divided by a baseline's or the
reference's result, so a random policy beating the reference breaks nothing. An episode without
the energy or the attitude (older records) cannot be scored: the row gets ``None`` ("n/a").
:func:`sensitivity` re-ranks with each constant halved and doubled, to show how much of the
order the constants decide.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from crawler_gym.envs.termination import TerminationParams
from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.robot.spec import RobotSpec

GRAVITY_MPS2 = 9.81
COT_SCALE = 1.0
TIP_OVER_DEG = TerminationParams.tip_over_deg


@dataclass(frozen=True)
class ScoreConstants:
    """The score's two constants: cost-of-transport scale (dimensionless) and attitude limit (deg)."""

    cot_scale: float = COT_SCALE
    tilt_limit_deg: float = TIP_OVER_DEG
    weight_n: float = RobotSpec().total_mass_kg * GRAVITY_MPS2

    def __post_init__(self) -> None:
        for name in ("cot_scale", "tilt_limit_deg", "weight_n"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")


def episode_score(record: EpisodeRecord, constants: ScoreConstants = ScoreConstants()) -> float | None:
    """One episode's cost-aware score in [0, 1]; ``None`` when a successful episode lacks a cost."""
    if not record.success:
        return 0.0
    energy, roll, pitch = (
        record.energy_j_per_m,
        record.max_abs_roll_over_terrain_rad,
        record.max_abs_pitch_over_terrain_rad,
    )
    if energy is None or roll is None or pitch is None:
        return None
    cost_of_transport = energy / constants.weight_n
    energy_factor = 1.0 / (1.0 + cost_of_transport / constants.cot_scale)
    tilt_deg = math.degrees(max(abs(roll), abs(pitch)))
    attitude_factor = max(0.0, 1.0 - tilt_deg / constants.tilt_limit_deg)
    return energy_factor * attitude_factor


def cost_aware_score(records: Sequence[EpisodeRecord], constants: ScoreConstants = ScoreConstants()) -> float | None:
    """Mean over families of the episodes' scores; ``None`` if any successful episode lacks a cost."""
    if not records:
        raise ValueError("no episodes to score")
    by_family: dict[str, list[float]] = {}
    for r in records:
        score = episode_score(r, constants)
        if score is None:
            return None
        by_family.setdefault(r.family, []).append(score)
    return float(np.mean([np.mean(v) for v in by_family.values()]))


VARIANTS: tuple[tuple[str, ScoreConstants], ...] = (
    ("as fixed", ScoreConstants()),
    ("CoT scale x 0.5", ScoreConstants(cot_scale=COT_SCALE / 2)),
    ("CoT scale x 2", ScoreConstants(cot_scale=COT_SCALE * 2)),
    ("tilt limit x 0.5", ScoreConstants(tilt_limit_deg=TIP_OVER_DEG / 2)),
    ("tilt limit x 2", ScoreConstants(tilt_limit_deg=TIP_OVER_DEG * 2)),
)


def sensitivity(
    records_by_policy: Mapping[str, Sequence[EpisodeRecord]],
) -> list[tuple[str, list[tuple[str, float | None]]]]:
    """Per variant of the constants: the policies and their scores, best first (n/a last)."""
    out = []
    for label, constants in VARIANTS:
        scores = [(p, cost_aware_score(records, constants)) for p, records in records_by_policy.items()]
        scores.sort(key=lambda ps: (ps[1] is None, -(ps[1] or 0.0), ps[0]))
        out.append((label, scores))
    return out


def render_sensitivity(records_by_policy: Mapping[str, Sequence[EpisodeRecord]], suite: str) -> list[str]:
    """The cost-aware score as fixed and with each constant halved and doubled, as Markdown lines."""
    if not records_by_policy:
        return []
    constants = ScoreConstants()
    lines = [
        f"### Cost-aware score (`{suite}`)",
        "",
        f"Each episode scores success x 1 / (1 + CoT / {constants.cot_scale:g}) x max(0, 1 - tilt / {constants.tilt_limit_deg:g} deg), "
        "mean per family, each family once. CoT: flipper energy per metre over the robot's weight "
        f"({constants.weight_n:.0f} N), so a scale of 1 halves an episode whose flippers spend the work of lifting "
        "the robot by the distance driven; tilt: the larger of max |roll| and max |pitch| beyond the terrain, "
        f"against the env's tip-over limit ({constants.tilt_limit_deg:g} deg). Both constants come from the robot "
        "and the env, not from any result; the rows below halve and double each to show how much of the order they decide.",
        "",
        "| constants | ranking (score) |",
        "|---|---|",
    ]
    for label, scores in sensitivity(records_by_policy):
        ranking = ", ".join(f"{p} ({'n/a' if s is None else f'{s:.3f}'})" for p, s in scores)
        lines.append(f"| {label} | {ranking} |")
    return lines + [""]

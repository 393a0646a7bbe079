"""What the reproduction runs: policy / robot variants.

The controller variants it names are ``module:factory`` policies of the library
(:data:`FACTORIES`, :mod:`crawler_gym.control.variants`), so their code is in the library's code
fingerprint and their episodes are cached like any built-in policy's; nothing here decides an
episode. (They were ``crawler_gym.paper.variants:<factory>`` while the package held the study; the
committed ``evaluate/paper/results.json`` names them at their new place.)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from crawler_gym.evaluation.metrics import EpisodeRecord
from crawler_gym.evaluation.suites import Suite, SuiteEntry
from crawler_gym.robot.spec import FIRST_HULL_SPEC
from evaluate.paper_study.suite import TASKS, task_of

FACTORIES = "crawler_gym.control.variants"

# The robot's numbers that differ between the first hull and the default one (a variant's overrides).
FIRST_HULL_CHANGES: dict[str, float] = {
    name: getattr(FIRST_HULL_SPEC, name)
    for name in ("hull_clearance_m", "hull_nose_chamfer_m", "track_mass_kg", "battery_mass_kg", "battery_x_m")
}


@dataclass(frozen=True)
class Variant:
    """One policy / robot combination run on some of the paper's tasks."""

    key: str
    label: str
    policy: str
    tasks: tuple[str, ...] = TASKS
    angles_deg: tuple[float, ...] | None = None  # restricts step_approach to these angles
    spec_changes: Mapping[str, float] = field(default_factory=dict)
    group: str = "main"  # main | reading | mechanism | physics | corridor

    def selects(self, entry: SuiteEntry) -> bool:
        task = task_of(entry.tags)
        if task not in self.tasks:
            return False
        return (
            self.angles_deg is None
            or task != "step_approach"
            or float(entry.terrain["approach_deg"]) in self.angles_deg
        )


BOUNDARY_ANGLES_DEG: tuple[float, ...] = (45.0, 50.0, 55.0)
MAIN_VARIANTS: tuple[Variant, ...] = (
    Variant("geometric", "geometric controller (ours)", "geometric"),
    Variant("synced", "synced baseline (left = right, centre line)", "synced"),
)
DIAGNOSTIC_VARIANTS: tuple[Variant, ...] = (
    Variant(
        "horizon_0.30",
        "look-ahead 0.3 s (first version)",
        f"{FACTORIES}:geometric_horizon_0_30",
        tasks=("step_approach", "corridor_wall"),
        group="reading",
    ),
    Variant(
        "joint_plane",
        "skeleton on the joint plane (first version)",
        f"{FACTORIES}:geometric_joint_plane",
        tasks=("step_approach", "corridor_wall"),
        group="reading",
    ),
    Variant(
        "level_roll",
        "target roll held at 0 (mechanism test)",
        f"{FACTORIES}:geometric_level_roll",
        tasks=("step_approach",),
        group="mechanism",
    ),
    Variant(
        "mu_0.6",
        "friction 0.6 (default 0.8)",
        "geometric",
        ("step_approach",),
        BOUNDARY_ANGLES_DEG,
        {"belt_friction": 0.6, "lateral_friction": 0.6},
        "physics",
    ),
    Variant(
        "mu_1.0",
        "friction 1.0",
        "geometric",
        ("step_approach", "irregular_side_steps"),
        BOUNDARY_ANGLES_DEG,
        {"belt_friction": 1.0, "lateral_friction": 1.0},
        "physics",
    ),
    Variant(
        "first_hull",
        "the first hull: 3 cm belly, vertical ends (default 8 cm, chamfered)",
        "geometric",
        ("step_approach", "irregular_side_steps"),
        BOUNDARY_ANGLES_DEG,
        FIRST_HULL_CHANGES,
        "physics",
    ),
    Variant(
        "com_0.10",
        "centre of mass 0.10 m above the axes (default 0.02)",
        "geometric",
        ("step_approach",),
        BOUNDARY_ANGLES_DEG,
        {"com_height_offset_m": 0.10},
        "physics",
    ),
    Variant(
        "mass_15",
        "body 15 kg (default 22)",
        "geometric",
        ("step_approach",),
        BOUNDARY_ANGLES_DEG,
        {"body_mass_kg": 15.0},
        "physics",
    ),
    Variant(
        "torque_120",
        "flipper torque 120 N m (default 60)",
        "geometric",
        ("step_approach",),
        BOUNDARY_ANGLES_DEG,
        {"flipper_max_torque_nm": 120.0},
        "physics",
    ),
    Variant(
        "speed_2.0",
        "flipper speed 2 rad/s (default 1)",
        "geometric",
        ("step_approach",),
        BOUNDARY_ANGLES_DEG,
        {"flipper_max_speed_radps": 2.0},
        "physics",
    ),
    Variant("fixed_level", "fixed flippers, level", "fixed", ("corridor_wall",), group="corridor"),
    Variant(
        "fixed_raised",
        "fixed flippers, fully raised (+90 deg)",
        f"{FACTORIES}:fixed_raised",
        ("corridor_wall",),
        group="corridor",
    ),
)


def run_variant(
    variant: Variant,
    suite: Suite,
    n_workers: int | None = None,
    cache_dir: str | Path | None = None,
    progress: bool = False,
) -> list[EpisodeRecord]:
    """Run ``variant`` on its entries of ``suite`` with the evaluation protocol.

    Variants that change the robot are not cached: the protocol's cache key is JSON and a
    :class:`RobotSpec` is not (they are few episodes).
    """
    from crawler_gym.evaluation.protocol import evaluate
    from crawler_gym.robot.spec import DEFAULT_SPEC

    env_kwargs = {"robot_spec": DEFAULT_SPEC.with_changes(**variant.spec_changes)} if variant.spec_changes else None
    return evaluate(
        variant.policy,
        suite,
        n_workers=n_workers,
        cache_dir=None if env_kwargs else cache_dir,
        progress=progress,
        name=variant.key,
        env_kwargs=env_kwargs,
        entries=variant.selects,
    )

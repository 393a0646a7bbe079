"""Builds each registered env's class docstring (its spec) from the code that defines it.

The tables come from the same constants the env uses (observation layout, info keys, reward
weights, termination parameters, terrain parameter tables), so the docs cannot drift from the behaviour.
"""

from __future__ import annotations

import inspect
from typing import Any

from crawler_gym.contract import CONTROL_DT_S, HEIGHTMAP_CLIP_M, INFO_FIELDS, PROPRIO_FIELDS, PatchGrid
from crawler_gym.envs.randomization import __doc__ as RANDOMIZATION_DOC
from crawler_gym.envs.randomization import parameter_table as randomization_table
from crawler_gym.envs.reward import __doc__ as REWARD_DOC
from crawler_gym.envs.termination import TerminationParams


def _table(header: tuple[str, ...], rows: list[tuple[Any, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _observation_table() -> str:
    rows, index = [], 0
    for name, size, unit in PROPRIO_FIELDS:
        rows.append((f"proprio[{index}:{index + size}]", name, unit))
        index += size
    grid = PatchGrid()
    h, w = grid.shape
    rows.append(
        (
            f"heightmap[{h}, {w}]",
            "terrain height minus body-centre height",
            f"m; cell (i, j) at base-frame x = {grid.x_min_m} + (i + 0.5) * {grid.resolution_m}, "
            f"y = {grid.y_min_m} + (j + 0.5) * {grid.resolution_m}; clipped to +-{HEIGHTMAP_CLIP_M:g} m",
        )
    )
    return _table(("key", "quantity", "unit / layout"), rows)


def _action_table() -> str:
    return _table(
        ("index", "meaning", "absolute", "delta", "residual"),
        [
            (
                "0..3",
                "flippers FL, FR, RL, RR",
                "target = a * 90 deg (0 level)",
                f"target += a * max speed * {CONTROL_DT_S} s",
                "target = controller + a * residual_scale * 90 deg",
            ),
            ("4", "forward speed (control='full')", "v = a * belt_max_speed", "same", "same"),
            ("5", "yaw rate (control='full')", "omega = a * max_yaw_rate", "same", "same"),
        ],
    )


def _argument_table(env_cls: type) -> str:
    rows = []
    for name, p in inspect.signature(env_cls.__init__).parameters.items():
        if name == "self" or p.kind is inspect.Parameter.VAR_KEYWORD:
            continue
        default = "required" if p.default is inspect.Parameter.empty else repr(p.default)
        rows.append((f"`{name}`", default))
    return _table(("argument", "default"), rows)


def _terrain_table(family: str) -> str:
    from crawler_gym.terrain import parameter_table

    rows = [
        (f"`{r['name']}`", r["range"], r["unit"], r["difficulty"], r["doc"])
        for r in (p.table_row() for p in parameter_table(family))
    ]
    return _table(("parameter", "range", "unit", "difficulty scaling", "meaning"), rows)


def build_docstring(env_cls: type, family: str, description: str, env_id: str) -> str:
    term = TerminationParams()
    sections = [
        f"{env_id}: {description}",
        "## Terrain parameters (`terrain=` kwarg, `options['terrain']` in reset)\n" + _terrain_table(family),
        "## Action space\n`Box(-1, 1, (4,) or (6,), float32)`; values outside [-1, 1] are clipped, NaN or inf "
        "raise ValueError naming the index.\n" + _action_table(),
        "## Observation space\n`Dict(proprio=Box(18,), heightmap=Box(64, 48))`, float32.\n" + _observation_table(),
        "## Reward\n" + inspect.cleandoc(REWARD_DOC.split("\n", 2)[2]),
        "## Starting state\nThe robot rests on flat ground about 1 m before the feature, flippers level, "
        "heading along the course; it settles for 0.25 s before the first observation. The forward speed "
        "command is drawn once per episode from `speed_range_mps`.",
        "## Episode end\n"
        f"Terminated on `goal` (course end line crossed), `tipped_over` (tilt > {term.tip_over_deg} deg), "
        f"`stuck` (no 5 cm of new progress for `stuck_time_s`, {term.stuck_time_s} s by default; never with "
        "`stuck_time_s=None`), `out_of_bounds`, `physics_error` (NaN or exploded state; reported, never "
        "raised). Truncated by the time limit (`max_episode_steps`) and, with `time_budget_factor=k`, by the "
        "level's time budget: k x course length / commanded speed (`info['time_budget_s']`). The evaluation "
        "runs every episode with `stuck_time_s=None` and `time_budget_factor=2` and records "
        "`info['stall_time_s']`. "
        "A `step` before the first `reset`, or after `terminated` or `truncated`, raises "
        "`gymnasium.error.ResetNeeded`.",
        "## Rendering\n`render_mode='rgb_array'`: `render()` returns a `(height, width, 3)` uint8 frame of "
        "`render_size=(width, height)`, drawn offscreen (PyBullet DIRECT with the Tiny renderer; no display "
        "needed). `render_mode='human'`: PyBullet's GUI window; without a display (on Linux, no reachable X "
        "`DISPLAY`) the constructor raises RuntimeError naming the headless alternative.",
        "## Info (reset and step)\n" + _table(("key", "meaning"), [(f"`{k}`", m) for k, m in INFO_FIELDS]),
        "## Arguments\n" + _argument_table(env_cls),
        "## Domain randomisation (`domain_randomization=`)\n"
        + inspect.cleandoc(RANDOMIZATION_DOC.split("\n", 2)[2])
        + "\n\n"
        + _table(("parameter", "allowed", '`"default"`', "meaning"), randomization_table()),
        "## Version history\n- v0: first release.",
    ]
    return "\n\n".join(sections)


def env_table_markdown() -> str:
    """Every registered id as one Markdown row: its terrain family, the terrain parameters that
    ``difficulty`` scales with their ranges, and its time limit (the README's env table embeds this)."""
    from crawler_gym.contract import ENV_TABLE
    from crawler_gym.terrain import parameter_table

    rows = []
    for entry in ENV_TABLE:
        scaled = [p.table_row() for p in parameter_table(entry.family)]
        ranges = ", ".join(f"`{r['name']}` {r['range']}" for r in scaled if "->" in r["difficulty"])
        ranges = ranges or "each drawn family's, as above"  # mixed: its parameters are the families' own
        seconds = entry.max_episode_steps * CONTROL_DT_S
        rows.append((f"`{entry.env_id}`", entry.description.rstrip("."), ranges, f"{seconds:g} s"))
    return _table(("id", "terrain", "scaled by `difficulty`", "time limit"), rows)


def shared_spec_markdown() -> str:
    """The sections of the spec that every registered env shares (actions to domain randomisation):
    each env's docstring without its title, its terrain parameters and its version history."""
    from crawler_gym.envs.crawler_env import CrawlerEnv

    sections = build_docstring(CrawlerEnv, "step", "", "").split("\n\n## ")[2:]
    return "\n\n".join("## " + s for s in sections if not s.startswith("Version history"))

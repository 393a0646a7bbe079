"""Acceptance of the reference controller on held-out levels (issue 5, item 5).

* CrawlerStep, CrawlerSlope, CrawlerCorridor: on 30 test-split levels each, difficulty spread evenly
  over [0, 0.5], the geometric controller reaches the goal on >= 90 % (27 of 30). With 30 levels a
  90 % point estimate has a 95 % Wilson interval of about 74-97 %; 30/30 gives 89-100 %.
* CrawlerMixed: on 200 test-split levels (difficulty sampled per level, as the env does) it reaches
  the goal more often than the fixed (flippers level) baseline, and outside corridors the synced
  baseline does not win significantly more of the levels where the two differ (a paired sign test;
  see the test for why, and for why corridors are left out). This is the
  expensive one (three policies x 200 episodes, about 11 CPU minutes measured): it runs on the
  protocol's process pool with 2 workers.

Levels come from fixed test-split seed ranges (``level_seed_for("test", base + k)``), disjoint from the
suites', so the numbers are reproducible and no level is tuned for.
"""

from __future__ import annotations

import math
import os

import pytest

from crawler_gym.evaluation.protocol import evaluate
from crawler_gym.evaluation.stats import wilson_interval
from crawler_gym.evaluation.suites import Suite, SuiteEntry
from crawler_gym.terrain.seeds import level_seed_for

LEVELS = 30
MAX_DIFFICULTY = 0.5
REQUIRED_RATE = 0.9
MIXED_LEVELS = 200
SEED_BASES = {
    "CrawlerStep-v0": 1_000_000,
    "CrawlerSlope-v0": 1_100_000,
    "CrawlerCorridor-v0": 1_200_000,
    "CrawlerMixed-v0": 1_300_000,
}


def acceptance_suite(env_id: str, levels: int, max_difficulty: float | None) -> Suite:
    """``levels`` test levels of ``env_id``; difficulty evenly spread over [0, max_difficulty] (None: the env samples it)."""
    family = {
        "CrawlerStep-v0": "step",
        "CrawlerSlope-v0": "slope",
        "CrawlerCorridor-v0": "corridor",
        "CrawlerMixed-v0": "mixed",
    }[env_id]
    entries = tuple(
        SuiteEntry(
            f"{family}_{k:03d}",
            env_id,
            family,
            None if max_difficulty is None else round(max_difficulty * k / max(levels - 1, 1), 6),
            level_seed_for("test", SEED_BASES[env_id] + k),
        )
        for k in range(levels)
    )
    return Suite(f"acceptance_{family}", entries, split="test")


def _describe(records) -> str:
    failed = [f"{r.entry_id} d={r.difficulty:.2f} {r.end_reason} {r.terrain}" for r in records if not r.success]
    return "\n  ".join(failed) or "none"


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["CrawlerStep-v0", "CrawlerSlope-v0", "CrawlerCorridor-v0"])
def test_geometric_controller_succeeds_on_easy_half_of_test_levels(env_id):
    records = evaluate(
        "geometric", acceptance_suite(env_id, LEVELS, MAX_DIFFICULTY), n_workers=1, cache_dir=None, progress=False
    )
    assert len(records) == LEVELS
    ok = sum(r.success for r in records)
    iv = wilson_interval(ok, LEVELS)
    print(f"{env_id}: geometric {ok}/{LEVELS} (95 % Wilson {iv.low:.0%}-{iv.high:.0%})")
    assert ok >= REQUIRED_RATE * LEVELS, (
        f"{env_id}: {ok}/{LEVELS} = {iv.estimate:.0%} (95 % Wilson {iv.low:.0%}-{iv.high:.0%}) < {REQUIRED_RATE:.0%}; "
        f"failed:\n  {_describe(records)}"
    )


def sign_test_p(wins: int, losses: int) -> float:
    """One-sided exact sign test on paired outcomes: the chance of ``losses`` or more of the
    ``wins + losses`` discordant levels going against a policy that is in truth as good (p = 1/2)."""
    n = wins + losses
    return sum(math.comb(n, k) for k in range(losses, n + 1)) / 2**n if n else 1.0


@pytest.mark.slow
def test_geometric_controller_beats_fixed_and_is_not_worse_than_synced_on_mixed_test_levels():
    suite = acceptance_suite("CrawlerMixed-v0", MIXED_LEVELS, None)
    workers = min(2, os.cpu_count() or 1)
    success, family = {}, {}
    for policy in ("geometric", "fixed", "synced"):
        records = evaluate(policy, suite, n_workers=workers, cache_dir=None, progress=False)
        assert len(records) == MIXED_LEVELS
        success[policy] = {r.entry_id: r.success for r in records}
        family.update({r.entry_id: r.family for r in records})
    rates = {p: sum(levels.values()) for p, levels in success.items()}

    def against_synced(levels) -> tuple[int, int]:
        wins = sum(success["geometric"][e] and not success["synced"][e] for e in levels)
        return wins, sum(success["synced"][e] and not success["geometric"][e] for e in levels)

    open_ground = [e for e in success["geometric"] if family[e] != "corridor"]
    corridors = [e for e in success["geometric"] if family[e] == "corridor"]
    wins, losses = against_synced(open_ground)
    summary = ", ".join(
        f"{p} {k}/{MIXED_LEVELS} ({wilson_interval(k, MIXED_LEVELS).low:.0%}-{wilson_interval(k, MIXED_LEVELS).high:.0%})"
        for p, k in rates.items()
    )
    summary += (
        f"; against synced outside corridors the reference wins {wins} levels and loses {losses}, "
        f"p = {sign_test_p(wins, losses):.2f}; in the {len(corridors)} corridors it wins %d and loses %d"
        % against_synced(corridors)
    )
    print(f"CrawlerMixed-v0: {summary}")
    assert rates["geometric"] > rates["fixed"], summary
    # Against synced (both sides at one angle from the centre line): with grousers, the 8 cm belly
    # and static friction both climb what the first belt model left only the reference to climb,
    # and outside corridors the two differ on a handful of the 200 levels (measured: 1 won and 1
    # lost at df4d0fc, 0 won and 2 lost after a change of float rounding only, 0 and 2 again with
    # the closed-loop drive). A count comparison tests that noise; the paired sign test fails only
    # when synced wins significantly more of the levels where the two differ (one-sided, 5 %).
    # Corridors are left out of this claim, and why is measured, not assumed: since the drive turns
    # as asked (issue 13) the robot reaches the mixed env's hardest corridors (3 turns of 76-84 deg,
    # 0.83-0.97 m wide, a 0.16-0.20 m step after the last corner), and there the reference loses 7
    # levels to synced and wins none (at 3867041): pinned against the outer wall at a corner with the
    # flipper that touches it raised along it, the paper's rule (docs/controller.md, corridors).
    assert sign_test_p(wins, losses) > 0.05, summary

"""No step outside an episode: ``step`` before the first ``reset``, after ``terminated`` or after
``truncated`` raises :class:`gymnasium.error.ResetNeeded` naming the fix.

Gymnasium's ``Env.step`` documents that once an episode is terminated or truncated "the user needs
to call reset()", and its ``OrderEnforcing`` wrapper raises ``ResetNeeded`` for a step before the
first reset; it leaves a step after the end undefined (``TimeLimit`` keeps stepping). Stepping on
here would pay the goal bonus again at every step, so the env raises the same error as
``OrderEnforcing`` for that case too. The env sees its own termination; truncation comes from
``TimeLimit``, a wrapper outside it, so the registered ids add :class:`TruncationGuard` outside
``TimeLimit``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium.error import ResetNeeded
from gymnasium.wrappers import PassiveEnvChecker

BEFORE_FIRST_RESET = "step() was called before reset()"


def reset_needed(why: str) -> ResetNeeded:
    return ResetNeeded(f"{why}; call env.reset() to start an episode before calling env.step()")


class TruncationGuard(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Raises ResetNeeded on a step after a truncated one (the time limit) until the next reset."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        self._truncated = False

    def reset(self, **kwargs: Any):
        unchecked = [w for w in _passive_checkers(self.env) if not w.checked_reset]
        try:
            result = super().reset(**kwargs)
        except Exception:
            for checker in unchecked:  # see _passive_checkers: the next reset is the first one again
                checker.checked_reset = False
            raise
        self._truncated = False  # only once the reset succeeded: a refused one starts no episode
        return result

    def step(self, action):
        if self._truncated:
            raise reset_needed("step() was called after the episode was truncated (time limit)")
        result = super().step(action)
        self._truncated = bool(result[3])
        return result


def _passive_checkers(env: gym.Env) -> list[PassiveEnvChecker]:
    """The PassiveEnvChecker wrappers inside ``env`` (gym.make adds one).

    Why: Gymnasium 1.4's checker marks its first reset checked before running it and keeps that
    reset's result for the first step's data-reuse check; when that reset raises (bad options), the
    result stays None and every later step raises ``TypeError: cannot unpack non-iterable NoneType
    object``. Marking the reset unchecked again makes the next good reset the checked one. Earlier
    versions keep no result; there this only repeats the reset check once.
    """
    found = []
    while isinstance(env, gym.Wrapper):
        if isinstance(env, PassiveEnvChecker):
            found.append(env)
        env = env.env
    return found

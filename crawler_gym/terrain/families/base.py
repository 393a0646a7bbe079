"""The Family record each family module exports as ``FAMILY``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from crawler_gym.robot.spec import RobotSpec
from crawler_gym.terrain.common import Layout
from crawler_gym.terrain.params import Param, format_table

# finalize(values, overrides, rng, spec) -> values: adjusts sampled values that depend on each other
# (signs, coupled limits) and validates combinations; it must leave overridden values as given.
Finalize = Callable[[dict[str, Any], Mapping[str, Any], np.random.Generator, RobotSpec], dict[str, Any]]
Build = Callable[[dict[str, Any], np.random.Generator, RobotSpec], Layout]


@dataclass(frozen=True)
class Family:
    name: str
    doc: str
    params: tuple[Param, ...]
    build: Build
    finalize: Finalize | None = None

    def table(self) -> str:
        return format_table(self.name, self.params)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

"""Features extractors for the crawler's Dict observation, selectable by name from ``<algo>.yml``.

``policy_kwargs: "dict(features_extractor_class='HeightmapCNN', features_extractor_kwargs=dict(features_dim=64))"``
picks one (:data:`EXTRACTORS` lists the names; :func:`crawler_gym.training.config.load_config`
refuses others). Without it SB3's ``CombinedExtractor`` feeds the policy the 64 x 48 height map as
3,072 raw inputs of its first layer.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class HeightmapCNN(BaseFeaturesExtractor):
    """A small CNN on ``obs["heightmap"]`` beside ``obs["proprio"]`` as it is.

    Convolutions of stride 2 (kernel 5, then 3; ReLU), one channel count each in ``channels``:
    64 x 48 -> 32 x 24 -> 16 x 12 -> 8 x 6 with the default three, so that the last cells span about
    0.3 m of terrain each, a flipper's length; flattened, then one linear layer to ``features_dim``
    (ReLU). The features are those ``features_dim`` values followed by the proprio vector, so the
    policy and value heads see the body state unfiltered. About 40k parameters at the defaults,
    against 200k in a [64] MLP layer on the raw map.
    """

    def __init__(self, observation_space: spaces.Dict, features_dim: int = 64, channels: Sequence[int] = (16, 32, 32)) -> None:
        heightmap, proprio = _check_space(observation_space)
        channels = tuple(channels)
        if not channels or any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in channels):
            raise ValueError(f"HeightmapCNN: channels={channels!r} must be one or more positive integers")
        if isinstance(features_dim, bool) or not isinstance(features_dim, int) or features_dim < 1:
            raise ValueError(f"HeightmapCNN: features_dim={features_dim!r} must be a positive integer")
        super().__init__(observation_space, features_dim + proprio.shape[0])
        layers: list[nn.Module] = []
        previous = 1
        for i, count in enumerate(channels):
            kernel = 5 if i == 0 else 3
            layers += [nn.Conv2d(previous, count, kernel, stride=2, padding=kernel // 2), nn.ReLU()]
            previous = count
        self.cnn = nn.Sequential(*layers, nn.Flatten())
        with torch.no_grad():
            flat = self.cnn(torch.zeros(1, 1, *heightmap.shape)).shape[1]
        self.project = nn.Sequential(nn.Linear(flat, features_dim), nn.ReLU())

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        terrain = self.project(self.cnn(observations["heightmap"].unsqueeze(1)))
        return torch.cat([terrain, observations["proprio"]], dim=1)


def _check_space(space: spaces.Space) -> tuple[spaces.Box, spaces.Box]:
    """The (heightmap, proprio) boxes of the crawler's observation space, or a clear error."""
    if not isinstance(space, spaces.Dict) or not {"heightmap", "proprio"} <= set(space.spaces):
        raise ValueError(f"HeightmapCNN needs a Dict observation with 'heightmap' and 'proprio' (crawler_gym.contract), got {space}")
    heightmap, proprio = space["heightmap"], space["proprio"]
    if len(heightmap.shape) != 2 or len(proprio.shape) != 1:
        raise ValueError(f"HeightmapCNN needs a 2-D heightmap and a 1-D proprio, got {heightmap.shape} and {proprio.shape}")
    return heightmap, proprio


EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {"HeightmapCNN": HeightmapCNN}

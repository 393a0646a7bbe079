"""Features extractors for the crawler's Dict observation, selectable by name from ``<algo>.yml``.

``policy_kwargs: "dict(features_extractor_class='HeightmapCNN', features_extractor_kwargs=dict(features_dim=64))"``
picks one (:data:`EXTRACTORS` lists the names; :func:`crawler_gym.training.config.load_config`
refuses others): :class:`HeightmapCNN` learns its encoding, :class:`HeightmapPool` pools the map
without parameters. Without either, SB3's ``CombinedExtractor`` feeds the policy the 64 x 48 height map as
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

    A 4 x 4 convolution of stride 4 (patches of 16 cm), then 3 x 3 ones of stride 2, ReLU after each,
    one channel count each in ``channels``: 64 x 48 -> 16 x 12 -> 8 x 6 with the default two, the
    last cells about 0.3 m of terrain each, a flipper's length; flattened, then one linear layer to
    ``features_dim`` (ReLU). The features are those ``features_dim`` values followed by the proprio
    vector, so the policy and value heads see the body state unfiltered. 50k parameters at the
    defaults, against 198k in each first [64] layer of the MLP heads on the raw map.

    Cost (PPO MultiInputPolicy [64, 64] heads, one torch thread, one busy-machine run alternating the
    two): a rollout step's forward of 2 observations 372 us against the MLP's 289, a training step's
    forward and backward of 256 12.4 ms against 6.4; 16 and 32 channels, 420 us and 19.0 ms.
    """

    def __init__(
        self, observation_space: spaces.Dict, features_dim: int = 64, channels: Sequence[int] = (8, 16)
    ) -> None:
        heightmap, proprio = _check_space(observation_space)
        channels = tuple(channels)
        if not channels or any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in channels):
            raise ValueError(f"HeightmapCNN: channels={channels!r} must be one or more positive integers")
        if isinstance(features_dim, bool) or not isinstance(features_dim, int) or features_dim < 1:
            raise ValueError(f"HeightmapCNN: features_dim={features_dim!r} must be a positive integer")
        super().__init__(observation_space, features_dim + proprio.shape[0])
        # The first layer cuts the map into patches of 4 x 4 cells (16 cm), the later ones halve it with
        # 3 x 3 kernels: the cheap kind, as PPO runs the extractor every step and thousands of times an update.
        layers: list[nn.Module] = [nn.Conv2d(1, channels[0], 4, stride=4), nn.ReLU()]
        for previous, count in zip(channels, channels[1:]):
            layers += [nn.Conv2d(previous, count, 3, stride=2, padding=1), nn.ReLU()]
        self.cnn = nn.Sequential(*layers, nn.Flatten())
        with torch.no_grad():
            flat = self.cnn(torch.zeros(1, 1, *heightmap.shape)).shape[1]
        self.project = nn.Sequential(nn.Linear(flat, features_dim), nn.ReLU())

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        terrain = self.project(self.cnn(observations["heightmap"].unsqueeze(1)))
        return torch.cat([terrain, observations["proprio"]], dim=1)


class HeightmapPool(BaseFeaturesExtractor):
    """``obs["heightmap"]`` pooled over ``cell`` x ``cell`` squares, the mean and the maximum of each
    (the maximum keeps a step's top edge, which a mean would smear), beside ``obs["proprio"]``.

    No parameters: it shrinks the map's 3,072 inputs to the heads' first layers to 2 x 192 at the
    default ``cell=4`` (16 cm squares), for agents whose updates run the first layers many times a
    step on this machine's CPU (SAC: actor, two critics and their targets on batches of 256).
    """

    def __init__(self, observation_space: spaces.Dict, cell: int = 4) -> None:
        heightmap, proprio = _check_space(observation_space, "HeightmapPool")
        rows, cols = heightmap.shape
        if isinstance(cell, bool) or not isinstance(cell, int) or cell < 1 or rows % cell or cols % cell:
            raise ValueError(
                f"HeightmapPool: cell={cell!r} must be a positive integer dividing the map's {rows} x {cols} cells"
            )
        super().__init__(observation_space, 2 * (rows // cell) * (cols // cell) + proprio.shape[0])
        self.mean = nn.Sequential(nn.AvgPool2d(cell), nn.Flatten())
        self.max = nn.Sequential(nn.MaxPool2d(cell), nn.Flatten())

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        heightmap = observations["heightmap"].unsqueeze(1)
        return torch.cat([self.mean(heightmap), self.max(heightmap), observations["proprio"]], dim=1)


def _check_space(space: spaces.Space, name: str = "HeightmapCNN") -> tuple[spaces.Box, spaces.Box]:
    """The (heightmap, proprio) boxes of the crawler's observation space, or a clear error."""
    if not isinstance(space, spaces.Dict) or not {"heightmap", "proprio"} <= set(space.spaces):
        raise ValueError(
            f"{name} needs a Dict observation with 'heightmap' and 'proprio' (crawler_gym.contract), got {space}"
        )
    heightmap, proprio = space["heightmap"], space["proprio"]
    if len(heightmap.shape) != 2 or len(proprio.shape) != 1:
        raise ValueError(f"{name} needs a 2-D heightmap and a 1-D proprio, got {heightmap.shape} and {proprio.shape}")
    return heightmap, proprio


EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {"HeightmapCNN": HeightmapCNN, "HeightmapPool": HeightmapPool}

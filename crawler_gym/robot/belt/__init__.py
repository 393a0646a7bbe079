"""Belt traction: how the crawler's tracks push on the ground and hold on it.

``model.py`` holds the model (its docstring states it and its limits), ``params.py`` its
parameters and skid-steer mixing, ``edges.py`` the terrain edges the grousers grip, ``inertia.py``
the robot's yaw inertia that a braked robot's stick elements are kept stable against.
"""

from crawler_gym.robot.belt.model import BeltModel
from crawler_gym.robot.belt.params import GRAVITY_MPS2, BeltParams, ResolvedBelt, skid_steer

__all__ = ["GRAVITY_MPS2", "BeltModel", "BeltParams", "ResolvedBelt", "skid_steer"]

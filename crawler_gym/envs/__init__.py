"""CrawlerEnv and its task pieces (actions, command, observation, reward, termination)."""

from crawler_gym.envs.crawler_env import CrawlerEnv
from crawler_gym.envs.registered import ENV_CLASSES

__all__ = ["CrawlerEnv", "ENV_CLASSES"]

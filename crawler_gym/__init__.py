"""crawler_gym: Gymnasium environments for flipper control of a four-flipper tracked crawler.

``import crawler_gym`` registers every id in :data:`ENV_IDS` (the env table of
:mod:`crawler_gym.contract`); ``gym.make("crawler_gym:CrawlerStep-v0")`` works without the import.
"""

from gymnasium.envs.registration import WrapperSpec, register, registry

from crawler_gym.contract import ENV_IDS, ENV_TABLE

__version__ = "0.1.0"

for _entry in ENV_TABLE:
    if _entry.env_id not in registry:
        register(
            id=_entry.env_id,
            entry_point=f"crawler_gym.envs.registered:{_entry.class_name}",
            max_episode_steps=_entry.max_episode_steps,
            # Outside TimeLimit, the only place a step after truncation shows (crawler_gym.envs.episode_guard).
            additional_wrappers=(WrapperSpec("TruncationGuard", "crawler_gym.envs.episode_guard:TruncationGuard", {}),),
        )

__all__ = ["ENV_IDS", "__version__"]

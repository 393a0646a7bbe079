# SAC hyperparameters keyed by env id, rl-zoo format (see ppo.yml beside it).
# The height map reaches the heads pooled (HeightmapPool: each 4 x 4 square's mean and maximum, 384
# values) and unnormalised (it is in metres already; only proprio is normalised): SAC samples and
# normalises a batch of 256 observations and their successors for every update, and runs the actor,
# two critics and their targets on them. With the raw, normalised map SAC trained at 79-89 env steps/s
# on this 2-core machine (CrawlerMixed-v0, 2 workers, quiet), with this at 128-140 (docs/training.md).
# crawler-gym train only: rl-zoo would pass the extractor's name on to SB3 unresolved.
default: &sac-defaults
  n_timesteps: !!float 1e5
  policy: MultiInputPolicy
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_obs_keys': ['proprio'], 'norm_reward': False}"
  buffer_size: 50000
  learning_starts: 2000
  batch_size: 256
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.01
  learning_rate: !!float 3e-4
  ent_coef: auto
  policy_kwargs: "dict(features_extractor_class='HeightmapPool', net_arch=[64, 64], log_std_init=-2.0)"

CrawlerMixed-v0:
  <<: *sac-defaults

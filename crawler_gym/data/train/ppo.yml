# PPO hyperparameters keyed by env id, rl-zoo format (`rl_zoo3.train --conf-file <this file>` reads it too).
# Keys other than the zoo's own (n_timesteps, policy, n_envs, normalize, policy_kwargs, env_kwargs)
# are PPO constructor arguments.
# A height-map CNN instead of the raw 3,072 map values (crawler-gym train only: rl-zoo would pass the
# name on to SB3 unresolved; docs/training.md):
#   policy_kwargs: "dict(features_extractor_class='HeightmapCNN', net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
default: &ppo-defaults
  n_timesteps: !!float 1e5
  policy: MultiInputPolicy
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 1024
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"

CrawlerMixed-v0:
  <<: *ppo-defaults

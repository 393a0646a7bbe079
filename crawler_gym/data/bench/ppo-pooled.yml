# The faster training layout that `crawler-gym bench --section training` times beside ppo.yml: the
# hyperparameters of the baselines' pooled experiment (ppo-cost-aware-pooled.yml in the repository's
# train/experiments/), kept here so that the bench runs from the wheel. The height map reaches the
# heads pooled (HeightmapPool: each 4 x 4 square's mean and maximum, 384 values instead of 3,072),
# only proprio is normalised, and 4 workers of 512 steps make the same 2,048-step rollout as 2 of 1,024.
default: &ppo-cost-aware-pooled
  n_timesteps: !!float 1e5
  policy: MultiInputPolicy
  n_envs: 4
  normalize: "{'norm_obs': True, 'norm_obs_keys': ['proprio'], 'norm_reward': False}"
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class='HeightmapPool', net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *ppo-cost-aware-pooled

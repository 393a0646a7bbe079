# sac-cost-aware.yml with state-dependent exploration (gSDE; Raffin et al., "Smooth Exploration for
# Robotic Reinforcement Learning"): the exploration noise is a function of the policy's features,
# drawn anew every train_freq steps, instead of fresh Gaussian noise on every step. With per-step
# noise, SAC's automatic entropy coefficient kept the noise up (ent_coef 1.0 -> 1.5 -> 1.1) while the
# cost-aware effort term (0.1) charged every jump of the flipper targets it caused: seed 0 of
# sac-cost-aware.yml ended its episodes with about -800 of flipper effort against +50 of progress
# (docs/training.md).
#   crawler-gym train --algo sac --env CrawlerMixed-v0 --config train/experiments/sac-cost-aware-sde.yml
default: &sac-cost-aware-sde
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
  use_sde: true
  use_sde_at_warmup: true
  policy_kwargs: "dict(features_extractor_class='HeightmapPool', net_arch=[64, 64], log_std_init=-2.0)"
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *sac-cost-aware-sde

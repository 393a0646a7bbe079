# sac.yml with ppo-cost-aware.yml's reward (flipper effort and jerk weights 0.1 against 0.02, roll
# penalised beyond 10 deg against 20), so that the three re-trained baselines (PPO, residual PPO,
# SAC) learn the same objective, the one weighted toward the leaderboard's costs.
#   crawler-gym train --algo sac --env CrawlerMixed-v0 --config train/experiments/sac-cost-aware.yml
default: &sac-cost-aware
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
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *sac-cost-aware

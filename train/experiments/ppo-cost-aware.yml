# ppo.yml with a reward weighted toward what the leaderboard's costs count: flipper effort and jerk
# x5 (0.1 each, against 0.02) and roll penalised beyond 10 deg (against 20): the residual agent of
# ppo.yml matched the reference's validation success at 4 x its flipper energy per metre
# (docs/training.md). Only the training env's reward changes; evaluation ignores the reward.
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --config train/experiments/ppo-cost-aware.yml
default: &ppo-cost-aware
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
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *ppo-cost-aware

# ppo-cost-aware.yml with a quarter of the initial exploration noise: log_std_init -2.0 against -1.0
# (std 0.14 against 0.37 of the action range, about +-3 deg of residual at residual_scale 0.25 against
# +-8). A lead for the residual agent, whose training success started at the reference's and stayed
# there while its deterministic residual cost energy on every family (docs/training.md).
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --curriculum --config train/experiments/ppo-cost-aware-small-std.yml
default: &ppo-cost-aware-small-std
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-2.0)"
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *ppo-cost-aware-small-std

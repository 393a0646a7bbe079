# ppo-cost-aware-small-std.yml with residual_scale 0.1 instead of 0.25: a residual of 1 adds 9 deg to
# the reference controller's angle instead of 22.5. The residual agents' deterministic residual keeps
# an offset of 0.1-0.2 of its range even on flat ground, which at 0.25 holds a flipper 2-4 deg off
# the controller's angle and jams it against a wall in narrow corridor turns (docs/training.md).
# residual_scale is an env kwarg, so crawler-gym eval reads it back from the run's config.yml.
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --curriculum --config train/experiments/ppo-residual-small-scale.yml
default: &ppo-residual-small-scale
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
    residual_scale: 0.1

CrawlerMixed-v0:
  <<: *ppo-residual-small-scale

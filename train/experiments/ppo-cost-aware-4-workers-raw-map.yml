# ppo-cost-aware-4-workers.yml with only proprio normalised, the raw map (metres relative to the body) into the
# MLP as it is: ppo-cost-aware-pooled.yml without the pooling (docs/training.md, "A faster layout").
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --config train/experiments/ppo-cost-aware-4-workers-raw-map.yml
default: &ppo-cost-aware-4-workers-raw-map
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *ppo-cost-aware-4-workers-raw-map

algo: sac
env_id: CrawlerMixed-v0
n_timesteps: 100000
policy: MultiInputPolicy
n_envs: 2
normalize:
  norm_obs: true
  norm_obs_keys:
  - proprio
  norm_reward: false
policy_kwargs:
  features_extractor_class: HeightmapPool
  net_arch:
  - 64
  - 64
  log_std_init: -2.0
env_kwargs:
  effort_weight: 0.1
  jerk_weight: 0.1
  roll_threshold_deg: 10.0
hyperparams:
  buffer_size: 50000
  learning_starts: 2000
  batch_size: 256
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.01
  learning_rate: 0.0003
  ent_coef: auto
  use_sde: true
  use_sde_at_warmup: true
source: crawler_gym/data/train/experiments/sac-cost-aware-sde.yml:CrawlerMixed-v0

algo: ppo
env_id: CrawlerMixed-v0
n_timesteps: 100000
policy: MultiInputPolicy
n_envs: 2
normalize:
  norm_obs: true
  norm_reward: false
policy_kwargs:
  net_arch:
    pi:
    - 64
    - 64
    vf:
    - 64
    - 64
  log_std_init: -2.0
env_kwargs:
  effort_weight: 0.1
  jerk_weight: 0.1
  roll_threshold_deg: 10.0
  residual_scale: 0.1
  terrain:
    proportions:
      step: 1.0
      random_steps: 1.0
      slope: 1.0
      stairs: 1.0
      corridor: 3.0
env_wrapper: []
hyperparams:
  n_steps: 1024
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
source: crawler_gym/data/train/experiments/ppo-residual-small-scale-corridors.yml:CrawlerMixed-v0

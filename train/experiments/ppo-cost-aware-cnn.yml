# ppo-cost-aware.yml (the residual baseline's config) with ppo-heightmap-cnn.yml's encoder: the
# height map through HeightmapCNN instead of into the MLP as 3,072 raw values. It compares the two
# encoders on the baseline's own reward (docs/training.md, "Encoder").
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --config train/experiments/ppo-cost-aware-cnn.yml
default: &ppo-cost-aware-cnn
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
  policy_kwargs: "dict(features_extractor_class='HeightmapCNN', features_extractor_kwargs=dict(features_dim=64, channels=[8, 16]), net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
  env_kwargs:
    effort_weight: 0.1
    jerk_weight: 0.1
    roll_threshold_deg: 10.0

CrawlerMixed-v0:
  <<: *ppo-cost-aware-cnn

# ppo.yml with the height map through HeightmapCNN (crawler_gym/training/extractors.py) instead of its
# 3,072 raw values into the MLP: the encoder comparison of docs/training.md.
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --config train/experiments/ppo-heightmap-cnn.yml
default: &ppo-cnn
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

CrawlerMixed-v0:
  <<: *ppo-cnn

# PPO hyperparameters keyed by env id, rl-zoo format (`rl_zoo3.train --conf-file <this file>` reads it too).
# Keys other than the zoo's own (n_timesteps, policy, n_envs, normalize, policy_kwargs, env_kwargs,
# env_wrapper, callback) are PPO constructor arguments.
# A height-map CNN instead of the raw 3,072 map values (crawler-gym train only: rl-zoo would pass the
# name on to SB3 unresolved; docs/training.md):
#   policy_kwargs: "dict(features_extractor_class='HeightmapCNN', net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"
# Layout, chosen by `crawler-gym bench --sections training` (docs/training.md, "Throughput"): 16 envs
# of 128 steps, which crawler-gym train steps in one worker process a core (8 envs each on 2 cores).
# An update sees the same 2,048 samples in the same 8 minibatches of 256 over the same 5 epochs as
# with the 2 envs of 1,024 steps that trained the baselines (train/experiments/); each env's stretch
# between value bootstraps is shorter (128 steps) and 16 level sequences run side by side, not 2.
# Torch threads: one, collecting and updating (crawler-gym train). Two for the updates, while the
# workers wait, took an update sample from 198-230 us to 146-201 in quiet windows of this 2-core
# machine, but to about 1,500 beside one other busy process (OpenMP threads waiting on each other);
# to try them on a dedicated machine, here (rl-zoo builds it too) or with `--update-threads 2`:
#   callback:
#     - crawler_gym.training.callbacks.UpdateThreadsCallback:
#         update_threads: 2
default: &ppo-defaults
  n_timesteps: !!float 1e5
  policy: MultiInputPolicy
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 128
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)"

CrawlerMixed-v0:
  <<: *ppo-defaults

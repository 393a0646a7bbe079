# ppo-cost-aware-small-std.yml with a charge on the residual itself (crawler_gym.training.wrappers
# .ResidualPenalty): weight * mean |residual| a second, so that an offset from the reference
# controller's angles must pay for itself. The env's effort terms charge only the targets' changes,
# and the committed residual agents spent 1.5-1.8x the reference's energy per metre on every family.
# A residual agent's config only (the wrapper refuses another action mode). Training-only: evaluation
# runs the plain env.
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --curriculum --config train/experiments/ppo-residual-penalty.yml
default: &ppo-residual-penalty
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
  env_wrapper:
    - crawler_gym.training.wrappers.ResidualPenalty:
        weight: 2.0

CrawlerMixed-v0:
  <<: *ppo-residual-penalty

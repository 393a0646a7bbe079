# ppo-residual-small-scale.yml with corridors drawn three times as often as each other family
# (3 of 7 levels instead of 1 of 5). The residual agents' constant flat-floor residual of a few degrees
# loses the reference's 90 deg corridor turns (docs/training.md, "Re-trained on the level-map
# reference"), a case too rare in the uniform mix for the policy gradient to see what it costs.
#   crawler-gym train --algo ppo --env CrawlerMixed-v0 --action-mode residual --curriculum --config train/experiments/ppo-residual-small-scale-corridors.yml
default: &ppo-residual-small-scale-corridors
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
    terrain:
      proportions: {step: 1.0, random_steps: 1.0, slope: 1.0, stairs: 1.0, corridor: 3.0}

CrawlerMixed-v0:
  <<: *ppo-residual-small-scale-corridors

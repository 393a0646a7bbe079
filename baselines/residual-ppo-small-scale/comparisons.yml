# Training variants compared on the validation suite (train.cards): seed 0, 300k steps
# each, --curriculum, otherwise this baseline's config (experiments/ppo-residual-small-scale.yml) unless
# a label names another. They ran at code 403174607477, with the reference on the observation's patch
# (before this baseline was re-trained on the level's grid map), so each table's reference row is that
# code's too (evaluate/validation/geometric-code-403174607477__validation.json).
"Residual scale: 0.25 or 0.1 of the flipper range (seed 0, 300k steps, the reference on the patch)":
  residual-ppo-small-std-curriculum-300k: "residual_scale 0.25 (experiments/ppo-cost-aware-small-std.yml), 300k"
  residual-ppo-scale01-300k: "residual_scale 0.1 (this baseline's config), 300k"
"Training layout: the raw map on 2 workers or the pooled map on 4 (seed 0, 300k steps, the reference on the patch)":
  residual-ppo-scale01-300k: "raw 64 x 48 map into the MLP, normalised, 2 workers x 1,024 steps (this baseline), 300k"
  residual-ppo-small-scale-pooled-300k: "HeightmapPool, proprio normalised, 4 workers x 512 steps (experiments/ppo-residual-small-scale-pooled.yml), 300k"

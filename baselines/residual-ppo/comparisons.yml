# Training variants of this baseline compared on the validation suite (train.cards):
# seed 0, 300k steps each, otherwise this baseline's config (experiments/ppo-cost-aware.yml) unless a label names another.
"Encoder: the height map into the MLP or through a small CNN (seed 0, 300k steps)":
  residual-ppo-300k: "MLP on the raw 64 x 48 map (this baseline), 300k"
  residual-ppo-cnn-300k: "HeightmapCNN (experiments/ppo-cost-aware-cnn.yml), 300k"
"Curriculum: difficulty drawn uniformly or promoted on success (seed 0, 300k steps)":
  residual-ppo-300k: "uniform difficulty (this baseline), 300k"
  residual-ppo-curriculum-300k: "--curriculum, 300k"
"Exploration noise: log_std_init -1 (this baseline) or -2, both with --curriculum (seed 0, 300k steps)":
  residual-ppo-curriculum-300k: "--curriculum, log_std_init -1 (this baseline's config), 300k"
  residual-ppo-small-std-curriculum-300k: "--curriculum, log_std_init -2 (experiments/ppo-cost-aware-small-std.yml), 300k"
"Residual penalty and residual scale, all with --curriculum and log_std_init -2 (seed 0, 300k steps)":
  residual-ppo-small-std-curriculum-300k: "neither (experiments/ppo-cost-aware-small-std.yml), 300k"
  residual-ppo-penalty-w2-300k: "ResidualPenalty weight 2 (experiments/ppo-residual-penalty.yml), 300k"
  residual-ppo-penalty-w8-300k: "ResidualPenalty weight 8 (the same file with weight 8), 300k"
  residual-ppo-scale01-300k: "residual_scale 0.1 (experiments/ppo-residual-small-scale.yml), 300k"
  residual-ppo-scale01-penalty-w2-300k: "residual_scale 0.1 and ResidualPenalty weight 2, 300k"

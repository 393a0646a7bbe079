# Training variants of this baseline compared on the validation suite (crawler_gym.training.cards):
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

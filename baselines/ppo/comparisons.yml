# Training variants of this baseline compared on the validation suite (train.cards):
# seed 0, 300k steps each, otherwise this baseline's config (experiments/ppo-cost-aware.yml) unless a label names another.
"Training layout: the raw map on 2 or 4 workers, the map unnormalised, or the pooled map on 4 (seed 0, 300k steps)":
  ppo-300k: "raw 64 x 48 map into the MLP, normalised, 2 workers x 1,024 steps (this baseline), 300k"
  ppo-pooled-300k: "HeightmapPool, proprio normalised, 4 workers x 512 steps (experiments/ppo-cost-aware-pooled.yml), 300k"
  ppo-4-workers-300k: "raw map, normalised, 4 workers x 512 steps (experiments/ppo-cost-aware-4-workers.yml), 300k"
  ppo-4-workers-raw-map-300k: "raw map, proprio normalised, 4 workers x 512 steps (experiments/ppo-cost-aware-4-workers-raw-map.yml), 300k"
  ppo-pooled-normalised-300k: "HeightmapPool, the map normalised too, 4 workers x 512 steps (experiments/ppo-cost-aware-pooled-normalised.yml), 300k"

"""Stable-Baselines3 training from rl-zoo-style YAML configs (``train/<algo>.yml``)."""

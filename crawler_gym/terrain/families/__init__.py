"""One module per terrain family; each exports ``FAMILY``."""

from crawler_gym.terrain.families import corridor, mixed, random_steps, slope, stairs, step

ALL = (step.FAMILY, random_steps.FAMILY, slope.FAMILY, stairs.FAMILY, corridor.FAMILY, mixed.FAMILY)

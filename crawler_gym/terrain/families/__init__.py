"""One module per terrain family; each exports ``FAMILY``."""

from crawler_gym.terrain.families import slope, step

ALL = (step.FAMILY, slope.FAMILY)

"""crawler_gym: Gymnasium environments for flipper control of a four-flipper tracked crawler."""

__version__ = "0.1.0"

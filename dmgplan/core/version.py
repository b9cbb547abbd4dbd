"""The version of dmgplan, written into built DMGs and cache keys."""

__version__ = "0.1.0"

"""QGDM decision service: quantum-game maneuver decisions for automated driving."""

__version__ = "0.1.0"

"""insertionctl: learned robotic insertion (InsertionNet 2.0) in simulation, driven by YAML task specs."""

__version__ = "0.1.0"

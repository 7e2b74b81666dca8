"""Errors raised by the simulation. None of them is ever swallowed silently."""


class SimulationError(Exception):
    """Base class of simulation errors."""


class SimulationUnstable(SimulationError):
    """The physics blew up: NaN state, joint speeds past their limits, or deep penetration."""


class SceneError(SimulationError):
    """The scene could not be built from the spec (e.g. a part PyBullet cannot represent)."""

"""Errors raised by the robot layer."""


class RobotError(Exception):
    """Base class of robot-layer errors."""


class IKDidNotConverge(RobotError):
    """Damped least-squares IK stopped before reaching the requested accuracy."""

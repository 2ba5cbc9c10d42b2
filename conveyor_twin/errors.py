"""Typed errors of the ROS-free core.

Only the outer layer (nodes, CLI) turns these into a one-line message and an exit status.
"""


class ConveyorTwinError(Exception):
    """Base of every error the core raises on purpose."""


class ConfigError(ConveyorTwinError, ValueError):
    """A parameter, parameters file or argument is missing, malformed or out of range.

    The message names what was wrong and what is allowed, on one line.
    """


class DivergenceError(ConveyorTwinError, ArithmeticError):
    """The integrated state stopped being finite.

    ``last_good_time_s`` is the simulation time of the last state that was finite.
    """

    def __init__(self, message: str, last_good_time_s: float):
        super().__init__(message)
        self.last_good_time_s = last_good_time_s

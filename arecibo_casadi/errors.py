"""Exceptions raised by arecibo_casadi.

Every solver failure carries its diagnostics so that a caller never has to
guess whether a returned number is trustworthy.
"""

from __future__ import annotations


class AreciboError(Exception):
    """Base class of every error raised by this package.

    Each class carries the ``arecibo`` command's exit code for it and the words that introduce its one line, so
    that the command's error boundary is one ``except`` (issue 34 item 6); ``arecibo --help`` lists the codes.
    """

    #: the exit code of the ``arecibo`` command (4: any other package error)
    exit_code = 4
    #: the words before the message on stderr ("configuration error: ...")
    label = ""


class ConfigError(AreciboError, ValueError):
    """A configuration value is outside its valid range.

    Raised before any CasADi graph is built. ``field`` is the dotted name of the
    offending field (for example ``platform.mass_kg``).
    """

    exit_code = 2
    label = "configuration error: "

    def __init__(self, field: str, value: object, valid: str, *, message: str | None = None):
        self.field = field
        self.value = value
        self.valid = valid
        super().__init__(message or f"{field} = {value!r} is invalid: must be {valid}")


class ConvergenceError(AreciboError, RuntimeError):
    """A nonlinear solve (equilibrium) did not converge.

    Attributes hold the diagnostics: the scaled residual norm reached, the
    number of iterations, and the solver's own message.
    """

    exit_code = 3
    label = "no convergence: "

    def __init__(self, message: str, *, residual_norm: float, iterations: int, detail: str = ""):
        self.residual_norm = residual_norm
        self.iterations = iterations
        self.detail = detail
        text = f"{message} (residual_norm={residual_norm:.3e}, iterations={iterations})"
        if detail:
            text += f": {detail}"
        super().__init__(text)


class IntegrationError(AreciboError, RuntimeError):
    """A time integration failed; ``time_reached_s`` says how far it got."""

    exit_code = 5
    label = "integration failed: "

    def __init__(self, message: str, *, time_reached_s: float, detail: str = ""):
        self.time_reached_s = time_reached_s
        self.detail = detail
        text = f"{message} (time reached {time_reached_s:.6g} s)"
        if detail:
            text += f": {detail}"
        super().__init__(text)

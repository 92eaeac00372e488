"""Exceptions with messages meant for a person: what is wrong, and what is accepted; the
named reasons a run fails for."""

from enum import StrEnum


class LagbenchError(Exception):
    """Base class of every error lagbench reports to a user."""


class ConfigError(LagbenchError, ValueError):
    """A scene, strategy, parameter or command-line value that cannot be used."""


class UnsupportedConfiguration(ConfigError):
    """Well-formed input that the chosen method cannot carry: a radius too small for the
    approximation's base, a periodic box for a Laplacian that triangulates the particles.
    ``lagbench run`` refuses it like any bad input (exit 2); a study records it as its case's
    failure (``failed: unsupported: ...``, :attr:`FailureReason.UNSUPPORTED`), so a
    stability map can show where a method stops being defined."""


class FailureReason(StrEnum):
    """Why a run stopped: every named failure, with its one-line meaning.

    A member is its tag (``str(FailureReason.NAN) == "nan"``), the ``<reason>`` of a run's
    status ``failed: <reason>: <detail>``.
    """

    PRESSURE_BLOWUP = (
        "pressure_blowup", "the pressure's magnitude exceeded p_limit times the scene's scale"
    )
    NAN = "nan", "a pressure, velocity or position became NaN or infinite"
    UNCONVERGED_SOLVE = (
        "unconverged_solve", "the linear solver missed its tolerance, or the matrix is singular"
    )
    DEGENERATE_CLOUD = "degenerate_cloud", "the particles admit no operator (no triangulation)"
    PARTICLE_ESCAPED = "particle_escaped", "a fluid particle crossed a wall"
    TIMESTEP_COLLAPSE = "timestep_collapse", "the Courant step fell below dt_min"
    ENERGY_GROWTH = (
        "energy_growth", "the fluid's energy grew by more than energy_limit times its scale"
    )
    UNSUPPORTED = (
        "unsupported", "the method is not defined for this configuration (refused before a step)"
    )
    NUMERICAL_ERROR = (
        "numerical_error", "a floating-point or linear-algebra error escaped the stepper's checks"
    )

    def __new__(cls, value: str, meaning: str):
        member = str.__new__(cls, value)
        member._value_ = value
        member.meaning = meaning
        return member


def failure_table() -> str:
    """The named failures as a Markdown table (reason, meaning)."""
    lines = ["| reason | meaning |", "| --- | --- |"]
    lines += [f"| `{reason}` | {reason.meaning} |" for reason in FailureReason]
    return "\n".join(lines)


class TooLarge(UnsupportedConfiguration):
    """A configuration whose particles would not fit in the machine's memory
    (lagbench.runtime.memory): ``lagbench run`` refuses it unless ``--force``; a study records it as
    its case's failure (``failed: unsupported: ... would make N particles ...``)."""


class SimulationFailure(LagbenchError):
    """A run that stopped for a named numerical reason.

    Parameters
    ----------
    reason : FailureReason
        Why it stopped.
    detail : str
        What was seen.
    """

    def __init__(self, reason: FailureReason, detail: str):
        if not isinstance(reason, FailureReason):
            raise TypeError(f"a SimulationFailure's reason is a FailureReason, got {reason!r}")
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail
        self.record = None
        """The StepRecord of the step that failed its checks, when it got that far."""
        self.iterations = 0
        """The iterations an unconverged solve spent (a solver that hands over counts them)."""

"""The exceptions meniscus raises. Each inherits from :class:`MeniscusError` and, where one
fits, from a built-in (``except ValueError`` catches a bad scenario or bad input)."""


class MeniscusError(Exception):
    """The base of every meniscus exception."""


class ScenarioError(MeniscusError, ValueError):
    """A scenario that cannot run, found before anything runs.

    Attributes: ``key`` (the dotted key path, ``"kinds[0].viscosity"``, or ``None``),
    ``value`` (as written, where the check names it) and ``allowed`` (what is allowed).
    """

    key = None
    value = None
    allowed = None


class InputError(MeniscusError, ValueError):
    """Bad arguments or arrays (a wrong shape or dtype, NaN, an unknown kind), refused before
    anything changed. The message names the argument and, for arrays, the row."""


class StepError(MeniscusError, RuntimeError):
    """A fault of a run: a non-finite value, a particle escaped from the box, a crushed fluid.

    Attributes: ``fault`` (the message with its likely cause), ``step``, ``particle`` (an
    index, where the fault names one, else ``None``), ``checkpoint`` (the last good one of a
    ``meniscus.run``, else ``None``) and, from ``Simulation.step``, ``steps_done`` (the steps
    of that call that succeeded before the fault; the simulation is left as before the call).
    """

    fault = None
    step = None
    particle = None
    checkpoint = None
    steps_done = None


class CheckpointError(MeniscusError, OSError):
    """A checkpoint that cannot be read or written (missing, truncated, corrupted, of another
    version). ``path`` names the file. A failed read changes nothing."""

    path = None


class RunError(MeniscusError, RuntimeError):
    """A run that cannot go on for a reason other than its scenario or a fault: an output
    folder holding another run, a file that cannot be written, the thread pool."""


class InternalError(MeniscusError, RuntimeError):
    """A panic inside meniscus (a bug): raised instead of crashing the interpreter."""

"""meniscus: pairwise-force SPH (Tartakovsky & Meakin 2005) for unsaturated flow in rock
fractures, over the same Rust code as the ``meniscus`` command.

* :class:`Scenario`: scenario files, built-ins and TOML, changed with ``set`` under the
  command line's checks.
* :func:`run`: a whole experiment through the run driver (outputs, checkpoints, resume).
* :class:`Simulation`: a particle simulation stepped from Python, its state as numpy arrays.
* :func:`fracture`, :class:`Fracture`: self-affine and measured fractures.
* :func:`validate`: the validation studies, their figures as a dict; :func:`contact_angle`:
  one sessile drop of the contact-angle study.
* :func:`retention`: the capillary pressure-saturation curve of a ``capillary`` run
  (``pc-rough``) with its van Genuchten and Brooks-Corey fits; :func:`relperm`: the
  relative permeabilities of layered ``relperm-slit`` runs with Corey fits.
* :func:`table`: a run's CSV table (``flux.csv``, ``profile.csv``, ``shape.csv``, ...) as
  numpy arrays by column: the permeability and relative-permeability curves, a drop's
  oscillation.

Errors are exceptions (:class:`ScenarioError`, :class:`InputError`, :class:`StepError`,
:class:`CheckpointError`, :class:`RunError`, :class:`InternalError`), all of them
:class:`MeniscusError`.
"""

from ._errors import (
    CheckpointError,
    InputError,
    InternalError,
    MeniscusError,
    RunError,
    ScenarioError,
    StepError,
)
from ._meniscus import (
    Fracture,
    Scenario,
    Simulation,
    __version__,
    contact_angle,
    fracture,
    relperm,
    retention,
    run,
    studies,
    validate,
)
from ._tables import table

__all__ = [
    "CheckpointError",
    "Fracture",
    "InputError",
    "InternalError",
    "MeniscusError",
    "RunError",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "StepError",
    "__version__",
    "contact_angle",
    "fracture",
    "relperm",
    "retention",
    "run",
    "studies",
    "table",
    "validate",
]

"""Type stubs of the meniscus package (the Rust module ``meniscus._meniscus``)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._errors import (
    CheckpointError as CheckpointError,
    InputError as InputError,
    InternalError as InternalError,
    MeniscusError as MeniscusError,
    RunError as RunError,
    ScenarioError as ScenarioError,
    StepError as StepError,
)

__version__: str

_Path = Union[str, "PathLike[str]"]
_Value = Union[bool, int, float, str, Sequence[Any], Dict[str, Any]]
_Rows = npt.ArrayLike
"""An ``(n, 3)`` array of floats (``z = 0`` in 2D)."""
_Kinds = Union[npt.ArrayLike, Sequence[str]]
"""``n`` kind indices (integers) or kind names (strings)."""

class Scenario:
    """A checked scenario of either form: particles, or a fracture invasion.

    Every way of making or changing one runs the command line's checks; a rejection raises
    :class:`ScenarioError` with ``key`` the dotted key path, and changes nothing.
    """

    @staticmethod
    def load(path: _Path) -> Scenario:
        """Reads and checks a scenario file (relative paths inside it are relative to it)."""
    @staticmethod
    def builtin(name: str) -> Scenario:
        """A built-in scenario by name (see :meth:`builtins`)."""
    @staticmethod
    def from_toml(text: str) -> Scenario:
        """Reads and checks scenario TOML text."""
    @staticmethod
    def builtins() -> List[str]:
        """The names of the built-in scenarios."""
    def set(self, key: str, value: _Value) -> Scenario:
        """Sets one dotted key (``"invasion.g"``, ``"kinds[0].viscosity"``) as
        ``meniscus run --set KEY=VALUE`` does, checked; returns the scenario."""
    @property
    def name(self) -> str:
        """The scenario's name (its default output folder is ``out/NAME``)."""
    @property
    def form(self) -> Literal["particles", "invasion"]:
        """Which form of scenario this is."""
    def to_toml(self) -> str:
        """The scenario as TOML text."""
    def to_dict(self) -> Dict[str, Any]:
        """The scenario as nested dicts and lists (a copy)."""
    def copy(self) -> Scenario:
        """A copy."""
    def __eq__(self, other: object) -> bool: ...

class Simulation:
    """A particle simulation driven step by step.

    Array properties return copies (new numpy arrays): rows follow the simulation's
    current order, which the cell sort changes at every step; ``ids`` follow a particle.
    """

    def __init__(self, scenario: Scenario, *, threads: int = 0, relax: bool = True) -> None:
        """The simulation of a particle scenario where ``meniscus run`` starts its run phase
        (after ``[relax]``, unless ``relax=False``)."""
    @staticmethod
    def from_arrays(
        positions: _Rows,
        kinds: _Kinds,
        *,
        velocities: Optional[_Rows] = None,
        kind_table: Sequence[Dict[str, Any]],
        interactions: Optional[npt.ArrayLike] = None,
        dim: Literal[2, 3],
        lo: Sequence[float],
        hi: Sequence[float],
        periodic: Sequence[bool],
        eos: Dict[str, float],
        dt: float,
        gravity: Optional[Sequence[float]] = None,
        walls: Optional[Sequence[Dict[str, Any]]] = None,
        kernel_range: float = 1.0,
        threads: int = 0,
    ) -> Simulation:
        """A simulation from arrays; settings checked as a scenario file's, particles by the
        core."""
    @staticmethod
    def load(path: _Path, *, threads: int = 0) -> Simulation:
        """The simulation of a checkpoint, bit for bit."""
    def save(self, path: _Path) -> None:
        """Writes a checkpoint atomically."""
    def step(self, n: int = 1) -> None:
        """``n`` steps with the GIL released; a fault raises :class:`StepError` and changes
        nothing."""
    def add_particles(
        self, positions: _Rows, kinds: _Kinds, velocities: Optional[_Rows] = None
    ) -> None:
        """Appends particles (new ids); checked first, nothing changes on error."""
    def set_velocities(self, velocities: _Rows) -> None:
        """Replaces every velocity; checked first, nothing changes on error."""
    def set_surfaces(
        self,
        lower: Optional[npt.ArrayLike],
        upper: Optional[npt.ArrayLike] = None,
        *,
        spacing: Tuple[float, float] = (1.0, 1.0),
        origin: Tuple[float, float] = (0.0, 0.0),
        bounce: str = "specular",
    ) -> None:
        """Sets a fracture's two reflecting surfaces (``(ny, nx)`` height grids); ``None``
        removes them."""
    @property
    def surface_bounces(self) -> int:
        """Mobile particles the surfaces put back in the last step."""
    def set_boundary_pressure_floor(self, floor: Optional[float]) -> None:
        """Floors boundary particles' pressure (``None``: the plain summation)."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """``(n, 3)`` positions (a copy)."""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """``(n, 3)`` velocities (a copy)."""
    @property
    def accelerations(self) -> Optional[npt.NDArray[np.float64]]:
        """``(n, 3)`` accelerations ``a(t)`` (a copy), or ``None`` until evaluated."""
    @property
    def densities(self) -> npt.NDArray[np.float64]:
        """``(n,)`` densities (a copy)."""
    @property
    def pressures(self) -> npt.NDArray[np.float64]:
        """``(n,)`` pressures (a copy)."""
    @property
    def kinds(self) -> npt.NDArray[np.uint8]:
        """``(n,)`` kind indices (a copy)."""
    @property
    def ids(self) -> npt.NDArray[np.uint32]:
        """``(n,)`` persistent ids (a copy)."""
    @property
    def masses(self) -> npt.NDArray[np.float64]:
        """``(n,)`` masses from the kinds."""
    @property
    def mobile(self) -> npt.NDArray[np.bool_]:
        """``(n,)``: fluid (True) or boundary particle (False)."""
    @property
    def kind_names(self) -> List[str]:
        """The kind names, in kind-index order."""
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def dim(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def scenario_toml(self) -> str:
        """The scenario its checkpoints hold."""
    def diagnostics(self) -> Dict[str, Any]:
        """``kinetic_energy``, ``momentum``, ``max_speed``, ``max_density``,
        ``count_per_kind``, ``particles``, ``time``, ``steps``, ``dt``."""
    def __len__(self) -> int: ...

class Fracture:
    """Two walls ``lower(x, y) < z < upper(x, y)``; arrays are ``(ny, nx)`` copies."""

    @staticmethod
    def from_file(
        aperture: Optional[_Path] = None,
        *,
        lower: Optional[_Path] = None,
        upper: Optional[_Path] = None,
        spacing: Optional[float] = None,
        unit: float = 1.0,
        edges: Literal["mirror", "periodic"] = "mirror",
        thickness: float = 16.0,
        resolution: int = 4,
    ) -> Fracture:
        """A measured fracture from CSV or ESRI ASCII grids."""
    @property
    def aperture(self) -> npt.NDArray[np.float64]: ...
    @property
    def lower(self) -> npt.NDArray[np.float64]: ...
    @property
    def upper(self) -> npt.NDArray[np.float64]: ...
    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @property
    def y(self) -> npt.NDArray[np.float64]: ...
    @property
    def size(self) -> Tuple[float, float]: ...
    @property
    def thickness(self) -> float: ...
    def stats(self) -> Dict[str, float]:
        """``min``, ``max``, ``mean``, ``std``, ``closed_fraction``, ``volume``,
        ``lower_min``, ``upper_max``, ``roughness``."""

def fracture(
    *,
    hurst: float = 0.7,
    size: Tuple[float, float] = (32.0, 32.0),
    aperture: Tuple[float, float] = (0.5, 9.0),
    seed: int = 1,
    resolution: int = 4,
    shift: Tuple[float, float] = (8.0, 4.0),
    thickness: float = 16.0,
    clamp: Optional[float] = None,
) -> Fracture:
    """A self-affine fracture, as ``meniscus fracture`` makes it."""

def run(
    scenario: Union[Scenario, str, None] = None,
    *,
    out: Optional[_Path] = None,
    threads: int = 0,
    resume: Optional[_Path] = None,
    force: bool = False,
    progress: Union[None, bool, Literal["bar", "lines", "none"]] = None,
    stop_at: Optional[Tuple[int, int]] = None,
) -> Dict[str, Any]:
    """Runs a scenario through the run driver, as ``meniscus run``; returns its report."""

def validate(
    name: str, *, quick: bool = True, out: Optional[_Path] = None, threads: int = 0
) -> Dict[str, Any]:
    """Runs a validation study; returns ``study``, ``quick``, ``passed``, ``seconds``,
    ``figures``, ``checks`` and ``files``."""

def contact_angle(
    ratio: float, *, dim: Literal[2, 3] = 2, radius: float = 2.0, threads: int = 0
) -> Dict[str, Any]:
    """One sessile drop of the contact-angle study at ``s_fb/s_ff = ratio``."""

def retention(dir: _Path, *, settle: float = 0.01, margin: float = 1.0) -> Dict[str, Any]:
    """The Pc(S) curve of a ``capillary`` run's folder (``pc-rough``) as ``meniscus retention``:
    writes ``retention.csv`` and ``retention_fit.csv`` and returns ``stages`` (a list of
    dicts), ``points`` (numpy arrays by column) and ``fits`` (per branch, van Genuchten's
    ``alpha``, ``n``, ``sr`` and Brooks-Corey's ``entry``, ``lambda``, ``sr``, each with its
    ``_err``, and ``rms``)."""

def relperm(single: _Path, runs: List[_Path]) -> Dict[str, Any]:
    """Relative permeabilities of two fluids in layers as ``meniscus relperm``: each
    ``relperm-slit`` folder's fluxes over the single-phase flux of the ``permeability-slit``
    folder ``single``. Returns ``single_flux``, ``points`` (numpy arrays: ``saturation``,
    ``kr_resident``, ``kr_invader``, ``below``, ``reference`` (the local cubic law's layered
    share), ``viscosity_ratio``), ``runs`` and the Corey fits ``corey_resident`` and
    ``corey_invader`` (``n``, ``n_err``, ``rms``, or None)."""

def studies() -> List[Tuple[str, str]]:
    """The validation studies: ``(name, description)``."""

def table(path: _Path) -> Dict[str, npt.NDArray[np.float64]]:
    """A run's CSV table (``flux.csv``, ``profile.csv``, ``shape.csv``, ...) as one float64
    array per column."""

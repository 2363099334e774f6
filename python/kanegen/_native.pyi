"""Type hints of ``kanegen._native``, the Rust extension module (python/src/lib.rs).

Array arguments are anything NumPy reads as float64: one state is a 1-D array, a batch a
2-D array with one state a row (1-D arguments are shared by every state of a batch, and
``t`` is a number or a 1-D array of one time a state). The results of a batch have a
leading axis of the batch's length. ``q`` are the coordinates (``Model.coordinates``),
``u`` the generalized speeds (``Model.speeds``: the coordinates' rates unless the model
says otherwise), ``inputs`` absent (zero), a mapping by name or an array
(``Model.inputs``). Coordinates are normalized first (unit quaternions, closed loops
assembled) for the models whose speeds are not their rates, as the command line does; a
loop that cannot be assembled gives NaN.
"""

from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Inputs = Union[None, Mapping[str, float], ArrayLike]

class KanegenError(ValueError):
    """An error of kanegen: the command line's message (a bad model or scenario file names
    its file, line, column and field)."""

def models() -> List[str]:
    """The names of the built-in models."""

def load(model: str, solver: Optional[str] = None) -> Model:
    """A built-in model by name or a model file by path; ``solver`` ``None``,
    ``"generated"`` or ``"generic"``."""

class Model:
    """A model ready to bind."""

    @property
    def name(self) -> str:
        """Its name (the model file's stem)."""
    @property
    def solver(self) -> str:
        """``generated`` (the emitted code) or ``generic`` (the numeric solver)."""
    @property
    def origin(self) -> str:
        """Its model file."""
    @property
    def description(self) -> str:
        """The description of its model file."""
    @property
    def source(self) -> str:
        """The text of its model file."""
    @property
    def argument(self) -> str:
        """What it was loaded from (a name or a path)."""
    @property
    def coordinates(self) -> List[str]:
        """The coordinates ``q``, in order."""
    @property
    def speeds(self) -> List[str]:
        """The generalized speeds ``u``, in order."""
    @property
    def dependent_speeds(self) -> List[str]:
        """The speeds nonholonomic constraints make dependent (not in ``u``)."""
    @property
    def speeds_are_rates(self) -> bool:
        """Whether ``u`` is ``q̇`` (else ``Bound.kinematics`` gives ``q̇``)."""
    @property
    def parameters(self) -> Dict[str, float]:
        """The parameters and their defaults, in order."""
    @property
    def inputs(self) -> List[str]:
        """The input names."""
    @property
    def points(self) -> List[str]:
        """The named points."""
    @property
    def bodies(self) -> List[str]:
        """The bodies (the ground excluded)."""
    def bind(self, params: Optional[Mapping[str, float]] = None, **kwargs: float) -> Bound:
        """Binds parameter values by name (the others keep their defaults), checked as the
        model file's are."""

class Bound:
    """A model with bound parameters."""

    @property
    def model(self) -> Model: ...
    @property
    def parameters(self) -> Dict[str, float]:
        """The bound values by name."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """``M(q)``: ``(n, n)`` or ``(N, n, n)``."""
    def forcing(self, t: ArrayLike, q: ArrayLike, u: ArrayLike, inputs: Inputs = None) -> Array:
        """``f`` of ``M u̇ = f``: ``(n,)`` or ``(N, n)``."""
    def qdd(self, t: ArrayLike, q: ArrayLike, u: ArrayLike, inputs: Inputs = None) -> Array:
        """``u̇ = M⁻¹ f``: ``(n,)`` or ``(N, n)``."""
    def kinetic_energy(self, q: ArrayLike, u: ArrayLike) -> Union[float, Array]:
        """A number, or ``(N,)``."""
    def potential_energy(self, q: ArrayLike) -> Union[float, Array]:
        """A number, or ``(N,)``."""
    def point_positions(self, q: ArrayLike) -> Array:
        """``(points, 3)`` or ``(N, points, 3)``, ground coordinates."""
    def point_velocities(self, q: ArrayLike, u: ArrayLike) -> Array:
        """``(points, 3)`` or ``(N, points, 3)``."""
    def point_accelerations(self, q: ArrayLike, u: ArrayLike, qdd: ArrayLike) -> Array:
        """``(points, 3)`` or ``(N, points, 3)``."""
    def body_rotations(self, q: ArrayLike) -> Array:
        """``R_N←body``: ``(bodies, 3, 3)`` or ``(N, bodies, 3, 3)``."""
    def body_angular_velocities(self, q: ArrayLike, u: ArrayLike) -> Array:
        """``(bodies, 3)`` or ``(N, bodies, 3)``."""
    def kinematics(self, q: ArrayLike, u: ArrayLike) -> Array:
        """``q̇ = N(q) u``: ``(n_q,)`` or ``(N, n_q)``."""
    def normalize(self, q: ArrayLike) -> Array:
        """The coordinates as the equations see them (unit quaternions, loops assembled)."""
    def dependent_speeds(self, t: ArrayLike, q: ArrayLike, u: ArrayLike) -> Array:
        """``(d,)`` or ``(N, d)``."""
    def input_matrix(self, t: ArrayLike, q: ArrayLike, u: ArrayLike, inputs: Inputs = None) -> Array:
        """``∂f/∂inputs``: ``(n, inputs)`` or ``(N, n, inputs)``."""
    def linearization(
        self,
        t: ArrayLike,
        q: ArrayLike,
        u: ArrayLike,
        qdd: Optional[ArrayLike] = None,
        inputs: Inputs = None,
    ) -> Tuple[Array, Array]:
        """``(K, C)``: ``K = ∂r/∂q`` ``(n, n_q)``, ``C = ∂r/∂u`` ``(n, n)`` of
        ``r = M u̇ − f`` (``qdd`` defaults to the state's own)."""
    def rhs(self, inputs: Union[Inputs, Callable[[float, Array], ArrayLike]] = None) -> Rhs:
        """A native right-hand side for ``scipy.integrate.solve_ivp``."""

class Rhs:
    """``ẏ = f(t, y)`` of ``y = [q, u]``, evaluated in Rust."""

    @property
    def nq(self) -> int:
        """The coordinates' count: ``y[:nq]`` is ``q``."""
    @property
    def nu(self) -> int:
        """The speeds' count: ``y[nq:]`` is ``u``."""
    def __call__(self, t: float, y: ArrayLike) -> Array:
        """1-D ``y`` → 1-D ``ẏ``; ``(n_y, k)`` (one state a column, as
        ``solve_ivp(..., vectorized=True)`` passes) → ``(n_y, k)``."""

def simulate_raw(
    path: Optional[str] = None,
    text: Optional[str] = None,
    origin: Optional[str] = None,
    solver: Optional[str] = None,
    overrides: Sequence[Tuple[str, float]] = ...,
) -> Dict[str, Any]: ...
def modes_json(
    model: str,
    at: Sequence[str] = ...,
    lock: Optional[str] = None,
    set: Sequence[str] = ...,
    inputs: Sequence[str] = ...,
    t: float = 0.0,
    solver: Optional[str] = None,
) -> str: ...
def tune_json(
    model: str,
    param: str,
    ratio: Optional[str] = None,
    frequency: Optional[float] = None,
    mode: Optional[int] = None,
    pair: Optional[str] = None,
    range: Optional[str] = None,
    root: str = "largest",
    at: Sequence[str] = ...,
    lock: Optional[str] = None,
    set: Sequence[str] = ...,
    inputs: Sequence[str] = ...,
    t: float = 0.0,
    solver: Optional[str] = None,
) -> str: ...

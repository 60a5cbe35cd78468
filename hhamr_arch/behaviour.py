"""Basic behaviours (paper sections 3.1 and 6.1).

A basic behaviour is a small class: it declares the actuator variables it contributes to,
the percepts it needs, optional parameters, and implements two hooks computing its
*motivation* and its *contributions* — with array code over every robot of every env at
once. Example (a wheeled robot; variables ``v`` linear velocity in m/s, ``w`` angular
velocity in rad/s, ``grip`` gripper command in [0, 1])::

    class GoToSiteParams(pydantic.BaseModel):
        site: str = "dock"
        speed: float = 0.5

    @register_behaviour("displacement_to_site")
    class DisplacementToSite(Behaviour):
        variables = ("v", "w")
        Params = GoToSiteParams

        def requirements(self) -> frozenset[str]:
            return frozenset({f"{self.params.site}_bearing", f"{self.params.site}_distance"})

        def motivation(self, percepts, ctx):
            d = percepts[f"{self.params.site}_distance"]          # (E, R)
            return np.clip(d / 2.0, 0.2, 1.0)

        def contributions(self, percepts, ctx):
            bearing = percepts[f"{self.params.site}_bearing"]    # (E, R)
            return {"v": self.params.speed * np.cos(bearing), "w": 1.5 * bearing}

        def accomplished(self, percepts, ctx):                   # optional, for fatigue
            return percepts[f"{self.params.site}_distance"] < 0.1

Hooks receive ``percepts`` (a mapping of arrays with leading axes ``(n_envs, n_robots)``)
and a :class:`TickContext`. They must return arrays of shape ``(n_envs, n_robots)`` (or
scalars); motivations must lie in ``[0, 1]``; the behaviour system checks both and names
the behaviour in its error (a hook that raises is reported as a :class:`BehaviourError`
naming the behaviour and the hook). A behaviour installed by migration
(:mod:`hhamr_arch.migration`) is not trusted: its results must also be real numbers, and
instead of an error a failure rolls it back to the implementation it replaced.

Hooks are called for **all** robots every tick (masking by the active submission happens
afterwards, which is the fastest batch strategy); a hook that
keeps per-robot state can read :attr:`Behaviour.active` to update it only where the
behaviour is active, allocate it in :meth:`Behaviour.setup` and reset it in
:meth:`Behaviour.on_activate`.

The base class owns the lifecycle — activation time per robot, fatigue bookkeeping and
tracing are kept by the behaviour system in arrays the behaviour can only read
(:attr:`Behaviour.active`, :attr:`Behaviour.activated_at`). :meth:`Behaviour.tick` is
final: subclasses that override it (or the other lifecycle members) are rejected when the
class is defined.

Registered behaviours (:data:`BEHAVIOURS`) are referred to by name in controller YAML.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar, TypeVar, final

import numpy as np
from numpy.typing import ArrayLike
from pydantic import BaseModel, ValidationError

from hhamr_arch.errors import Issue, SpecError, issues_from_validation_error
from hhamr_arch.registry import Registry
from hhamr_arch.util.arrays import BoolArray, FloatArray

__all__ = [
    "BEHAVIOURS",
    "Behaviour",
    "BehaviourError",
    "TickContext",
    "make_behaviour",
    "register_behaviour",
]

Percepts = Mapping[str, Any]
ArrayT = TypeVar("ArrayT", bound=np.ndarray)

_SEALED = ("tick", "active", "activated_at", "index", "rng", "_bind", "_bound", "time_active")


class BehaviourError(RuntimeError):
    """A behaviour's hook returned something invalid (wrong shape, missing variable...)."""


class TickContext:
    """What every hook can read about the current tick (shared by all behaviours).

    Args:
        time: Simulation time of the tick, in seconds (injected; never the wall clock).
        dt: Seconds since the previous tick (0 at the first tick after a reset).
        shape: ``(n_envs, n_robots)``.
        tick: Number of ticks since the last reset (0 for the first).

    Attributes:
        time: Simulation time in seconds.
        dt: Time step in seconds.
        shape: ``(n_envs, n_robots)``.
        tick: Tick counter.

    """

    __slots__ = ("dt", "shape", "tick", "time")

    def __init__(self, time: float, dt: float, shape: tuple[int, int], tick: int = 0):
        self.time = time
        self.dt = dt
        self.shape = shape
        self.tick = tick


class Behaviour:
    """Base class of basic behaviours (see the module docstring for an example).

    Class attributes to declare in subclasses:

    * ``variables``: actuator variables the behaviour contributes to (non-empty tuple).
    * ``requires``: percept names it reads (override :meth:`requirements` when they depend
      on the parameters).
    * ``Params``: optional pydantic model of the parameters (use ``extra="forbid"``).
    * ``goal_oriented``: ``False`` for the paper's non-goal-oriented behaviours (section 3.5,
      e.g. landmark following); informative only.

    Hooks to implement: :meth:`motivation`, :meth:`contributions`; optional
    :meth:`accomplished`, :meth:`setup`, :meth:`on_activate`.

    Args:
        params: Parameters (a mapping validated against ``Params``, or a ``Params``
            instance); ``None`` for the defaults.
        name: Instance name (the key under ``behaviours:`` in YAML; py_trees' convention:
            ``name`` is the instance's); defaults to the registered type name.

    Raises:
        SpecError: If the parameters are invalid (issues located under ``params``).

    Attributes:
        type_name: Registered type name (class attribute, set by
            :func:`register_behaviour`; the ``type:`` of a behaviour entry in YAML).
        name: Name of this instance in its behaviour system.
        params: The validated parameters (``None`` without a ``Params`` model).

    """

    type_name: ClassVar[str] = ""
    variables: ClassVar[tuple[str, ...]] = ()
    requires: ClassVar[tuple[str, ...]] = ()
    Params: ClassVar[type[BaseModel] | None] = None
    goal_oriented: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any):
        super().__init_subclass__(**kwargs)
        for attr in _SEALED:
            if attr in cls.__dict__:
                raise TypeError(
                    f"behaviour class {cls.__name__} must not override '{attr}': the base "
                    "class owns the lifecycle; implement motivation() and contributions() "
                    "(and optionally accomplished(), setup(), on_activate())"
                )

    def __init__(self, params: Mapping[str, Any] | BaseModel | None = None, *, name: str = ""):
        self.name: str = name or type(self).type_name or type(self).__name__
        self.params: Any = self._validate_params(params)
        self._index = -1
        self._active: BoolArray | None = None
        self._activated_at: FloatArray | None = None
        self._rng: np.random.Generator | None = None
        self._var_slots: tuple[tuple[str, int], ...] = ()
        self._has_accomplished = type(self).accomplished is not Behaviour.accomplished
        # set by the behaviour system on a migrated (untrusted) implementation: its hooks'
        # results must also be real numbers (no complex, object or string values)
        self._strict = False

    @classmethod
    def _validate_params(cls, params: Mapping[str, Any] | BaseModel | None) -> Any:
        model = cls.Params
        if model is None:
            if params:
                raise SpecError(
                    Issue(
                        "params",
                        f"behaviour '{cls.type_name or cls.__name__}' takes no parameters, got "
                        f"{sorted(dict(params))}",
                    )
                )
            return None
        if isinstance(params, model):
            return params
        raw = params.model_dump() if isinstance(params, BaseModel) else dict(params or {})
        try:
            return model.model_validate(raw)
        except ValidationError as err:
            raise SpecError(
                issues_from_validation_error(err, "params", {"": list(model.model_fields)})
            ) from None

    # ---------------------------------------------------------------- user hooks

    def requirements(self) -> frozenset[str]:
        """Return the percept names this behaviour reads (default: ``requires``).

        Returns:
            Percept names; override when they depend on the parameters.

        """
        return frozenset(self.requires)

    def setup(self, shape: tuple[int, int], rng: np.random.Generator) -> None:
        """Allocate per-robot state (called by the behaviour system at every reset).

        Args:
            shape: ``(n_envs, n_robots)``.
            rng: This behaviour's own random generator (derived from the reset seed).

        """

    def on_activate(self, mask: BoolArray, ctx: TickContext) -> None:
        """React to robots for which this behaviour just became active.

        Called before the hooks of the tick in which the activation happens, only when at
        least one robot activates it.

        Args:
            mask: ``(n_envs, n_robots)``, true where the behaviour was just activated.
            ctx: The tick context.

        """

    def motivation(self, percepts: Percepts, ctx: TickContext) -> ArrayLike:
        """Compute the motivation of every robot (paper "Motivation Update").

        Args:
            percepts: Percept arrays with leading axes ``(n_envs, n_robots)``.
            ctx: The tick context.

        Returns:
            Motivations in ``[0, 1]``, shape ``(n_envs, n_robots)`` (or a scalar).

        """
        raise NotImplementedError

    def contributions(self, percepts: Percepts, ctx: TickContext) -> Mapping[str, ArrayLike]:
        """Compute the contribution to each declared variable (paper "Contribution Update").

        Args:
            percepts: Percept arrays with leading axes ``(n_envs, n_robots)``.
            ctx: The tick context.

        Returns:
            One entry per declared variable, each of shape ``(n_envs, n_robots)`` (or a
            scalar).

        """
        raise NotImplementedError

    def accomplished(self, percepts: Percepts, ctx: TickContext) -> ArrayLike | None:
        """Say where the behaviour's goal is accomplished (restarts its fatigue clock).

        Args:
            percepts: Percept arrays.
            ctx: The tick context.

        Returns:
            Boolean ``(n_envs, n_robots)``, or ``None`` (default) for "never".

        """
        return None

    # ---------------------------------------------------------------- lifecycle (sealed)

    @final
    @property
    def index(self) -> int:
        """Global index of this behaviour in its behaviour system (-1 if not bound)."""
        return self._index

    @final
    @property
    def active(self) -> BoolArray:
        """Read-only ``(n_envs, n_robots)`` mask of robots where this behaviour is active.

        Raises:
            RuntimeError: If the behaviour is not part of a behaviour system yet.

        """
        return self._bound(self._active)

    @final
    @property
    def activated_at(self) -> FloatArray:
        """Read-only ``(n_envs, n_robots)`` simulation time of the last activation.

        Only meaningful where :attr:`active` is true.

        Raises:
            RuntimeError: If the behaviour is not part of a behaviour system yet.

        """
        return self._bound(self._activated_at)

    @final
    def _bound(self, array: ArrayT | None) -> ArrayT:
        """Return ``array``, a view the system bound; raise if the behaviour is not bound."""
        if array is None:
            raise RuntimeError(f"behaviour '{self.name}' is not bound to a system")
        return array

    @final
    def time_active(self, time: float) -> FloatArray:
        """Seconds since activation at ``time`` (0 where inactive).

        Args:
            time: Current simulation time.

        Returns:
            ``(n_envs, n_robots)`` array.

        """
        return np.where(self.active, time - self.activated_at, 0.0)

    @final
    @property
    def rng(self) -> np.random.Generator:
        """Random generator of this behaviour, derived from the seed of the last reset.

        Raises:
            RuntimeError: Before the first reset of the behaviour system.

        """
        if self._rng is None:
            raise RuntimeError(f"behaviour '{self.name}' has not been reset yet")
        return self._rng

    @final
    def _bind(
        self,
        index: int,
        active: BoolArray,
        activated_at: FloatArray,
        variable_index: Mapping[str, int],
    ) -> None:
        """Attach the behaviour to its system (called by the behaviour system only)."""
        self._index = index
        a = active.view()
        a.flags.writeable = False
        t = activated_at.view()
        t.flags.writeable = False
        self._active = a
        self._activated_at = t
        self._var_slots = tuple((v, variable_index[v]) for v in self.variables)

    @final
    def tick(
        self,
        percepts: Percepts,
        ctx: TickContext,
        motivation_out: FloatArray,
        contribution_out: FloatArray,
        accomplished_out: BoolArray,
    ) -> None:
        """Run the hooks for one tick and store their checked results (final).

        Args:
            percepts: Percept arrays.
            ctx: The tick context.
            motivation_out: ``(n_envs, n_robots)`` buffer receiving the motivation.
            contribution_out: ``(n_variables, n_envs, n_robots)`` buffer of the system's
                variables; the rows of this behaviour's variables are written.
            accomplished_out: ``(n_envs, n_robots)`` buffer receiving the accomplishment
                flags (false when the hook returns ``None``).

        Raises:
            BehaviourError: If a hook returns a wrong shape, misses a declared variable or
                returns an undeclared one; the message names the behaviour.

        """
        shape = ctx.shape
        strict = self._strict
        m = self.motivation(percepts, ctx)
        if getattr(m, "shape", ()) not in (shape, ()):
            self._shape_error("motivation()", m, shape)
        if strict:
            self._check_real("motivation()", m)
        motivation_out[...] = m
        contribs = self.contributions(percepts, ctx)
        try:
            for var, row in self._var_slots:
                val = contribs[var]
                if getattr(val, "shape", ()) not in (shape, ()):
                    self._shape_error(f"contributions()['{var}']", val, shape)
                if strict:
                    self._check_real(f"contributions()['{var}']", val)
                contribution_out[row] = val
        except KeyError as err:
            raise BehaviourError(
                f"behaviour '{self.name}' ({type(self).__name__}): contributions() "
                f"did not return declared variable {err}; it returned {sorted(contribs)}, "
                f"declared variables are {list(self.variables)}"
            ) from None
        except TypeError:
            raise BehaviourError(
                f"behaviour '{self.name}' ({type(self).__name__}): contributions() "
                f"must return a mapping variable -> array, got {type(contribs).__name__}"
            ) from None
        if len(contribs) != len(self._var_slots):
            extra = sorted(set(contribs) - set(self.variables))
            raise BehaviourError(
                f"behaviour '{self.name}' ({type(self).__name__}): contributions() "
                f"returned undeclared variables {extra}; declared variables are "
                f"{list(self.variables)} (add them to `variables`)"
            )
        if not self._has_accomplished:
            return  # the buffer stays False (the system clears it at reset and on binding)
        acc = self.accomplished(percepts, ctx)
        if acc is None:
            accomplished_out[...] = False
        else:
            if getattr(acc, "shape", ()) not in (shape, ()):
                self._shape_error("accomplished()", acc, shape)
            if strict:
                self._check_real("accomplished()", acc)
            accomplished_out[...] = acc

    def _check_real(self, what: str, value: Any) -> None:
        """Refuse a hook result that is not real numbers (checked on migrated behaviours)."""
        dtype = getattr(value, "dtype", None)
        if dtype is None:
            ok = isinstance(value, int | float)
        else:
            ok = dtype.kind in "biuf"
        if not ok:
            got = type(value).__name__ if dtype is None else f"dtype {dtype}"
            raise BehaviourError(
                f"behaviour '{self.name}' ({type(self).__name__}): {what} returned "
                f"{got}; expected real numbers (float, int or bool), an (n_envs, n_robots) "
                "array or a scalar"
            )

    def _shape_error(self, what: str, value: Any, shape: tuple[int, int]) -> None:
        got = getattr(value, "shape", None)
        raise BehaviourError(
            f"behaviour '{self.name}' ({type(self).__name__}): {what} returned "
            f"shape {got}, expected (n_envs, n_robots) = {shape} or a scalar"
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, params={self.params!r})"


BEHAVIOURS: Registry[type[Behaviour]] = Registry("behaviour")
"""The registry of behaviour classes, by the name YAML files use."""

BehaviourT = TypeVar("BehaviourT", bound=type[Behaviour])


def _check_class(cls: type[Behaviour], name: str) -> None:
    where = f"behaviour class {cls.__name__} (registered as '{name}')"
    if not (isinstance(cls, type) and issubclass(cls, Behaviour)):
        raise TypeError(f"{where} must subclass hhamr_arch.behaviour.Behaviour")
    vs = cls.variables
    if (
        not isinstance(vs, tuple)
        or not vs
        or not all(isinstance(v, str) and v for v in vs)
        or len(set(vs)) != len(vs)
    ):
        raise TypeError(
            f"{where}: `variables` must be a non-empty tuple of distinct actuator variable "
            f"names, e.g. ('v', 'w'); got {vs!r}"
        )
    rq = cls.requires
    if not isinstance(rq, tuple) or not all(isinstance(r, str) and r for r in rq):
        raise TypeError(f"{where}: `requires` must be a tuple of percept names; got {rq!r}")
    if cls.Params is not None and not (
        isinstance(cls.Params, type) and issubclass(cls.Params, BaseModel)
    ):
        raise TypeError(f"{where}: `Params` must be a pydantic BaseModel subclass or None")
    for hook in ("motivation", "contributions"):
        if getattr(cls, hook) is getattr(Behaviour, hook):
            raise TypeError(f"{where} must implement {hook}()")


def register_behaviour(
    name: str, *, replace: bool = False, registry: Registry[type[Behaviour]] | None = None
) -> Callable[[BehaviourT], BehaviourT]:
    """Register a behaviour class under ``name`` (class decorator).

    Args:
        name: The name controller YAML files use (``type:`` of a behaviour entry).
        replace: Allow replacing an existing registration (behaviour migration).
        registry: Registry to add to (default :data:`BEHAVIOURS`).

    Returns:
        A decorator that checks the class declarations, sets ``cls.type_name`` and registers it.

    Raises:
        TypeError: If the class does not declare valid ``variables``/``requires``/``Params``
            or does not implement the hooks.

    """
    reg = BEHAVIOURS if registry is None else registry

    def deco(cls: BehaviourT) -> BehaviourT:
        _check_class(cls, name)
        cls.type_name = name
        reg.add(name, cls, replace=replace)
        return cls

    return deco


def make_behaviour(
    type_name: str,
    params: Mapping[str, Any] | None = None,
    *,
    name: str = "",
    registry: Registry[type[Behaviour]] | None = None,
) -> Behaviour:
    """Instantiate a registered behaviour by its type name.

    Args:
        type_name: Registered behaviour name.
        params: Raw parameters.
        name: Instance name.
        registry: Registry to use (default :data:`BEHAVIOURS`).

    Returns:
        The behaviour instance.

    Raises:
        SpecError: Unknown type (issue at ``type``, listing the known behaviours) or invalid
            parameters (issues under ``params``).

    """
    reg = BEHAVIOURS if registry is None else registry
    if type_name not in reg:
        raise SpecError(
            Issue("type", f"unknown behaviour '{type_name}'; known behaviours are {reg.names()}")
        )
    return reg.get(type_name)(params, name=name)

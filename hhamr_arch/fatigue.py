"""The fatigue factor (paper section 3.2, Figure 4).

The fatigue factor ``f = rise * fall`` in ``[0, 1]`` weights a behaviour according to the
time elapsed since its activation, so that a behaviour that stays active without
accomplishing its goal fades out and lets the other behaviours of the submission get the
robot out of a non-progressing situation.

Timeline of one activation cycle, with ``t`` the time since (re)activation, in seconds
of *simulation* time (injected by the caller; never the wall clock)::

    rise:  0 --linear--> 1 at t = rise_time, then 1
    fall:  1 until t = fatigue_time
           1 --linear--> 0 over fall_time (reaches 0 at t = fatigue_time + fall_time)
           0 held for block_time (until t = fatigue_time + fall_time + block_time)
    cycle: P = fatigue_time + fall_time + block_time; at t = P the block expires, the clock
           restarts and the behaviour is re-introduced progressively (rise from 0 again).

So the four times are *durations measured from the start of the previous phase*:
``fatigue_time`` from activation, ``fall_time`` after ``fatigue_time`` and ``block_time``
after the fall has reached 0. Relations enforced by :class:`FatigueParams` and
:func:`check_fatigue_times`: all times ``>= 0``; only ``fatigue_time`` may be infinite
(``inf`` or ``None`` in YAML = the behaviour never fatigues); ``fatigue_time >= rise_time``
(the behaviour has fully risen before it can fatigue); and the cycle ``P > 0``. With
``rise_time = 0`` the rise subfactor is 1 from the first instant; with ``fall_time = 0`` the
fall is a step (1 up to and including ``fatigue_time``, 0 just after: the limit of the ramp).
The paper names three parameters (rising, fatigue and blocking times) but also describes a
falling phase; its duration is the fourth parameter, ``fall_time``.

Lifecycle (implemented by :class:`FatigueClock`, used by the behaviour system):

* **Activation** (the behaviour's submission becomes active for a robot and the behaviour was
  not active before): both clocks start, ``t = 0``, so ``rise = 0``.
* **Goal accomplished** (the behaviour's optional ``accomplished`` hook is true): the *fall*
  clock restarts, so ``fall = 1`` again and the behaviour stays at full weight as long as it
  keeps accomplishing its goal; the rise clock is not affected. This ends a fall or a block in
  progress. Fatigue only penalises behaviours that remain active *without* accomplishing
  their goal, as the paper says.
* **Block expiry** (``t_fall >= P``): both clocks restart at the instant the block expired
  (not at the tick that notices it), so the behaviour is re-introduced with a new rise.
* **Deactivation**: the factor is 0 and the clocks are forgotten; a later activation starts
  afresh.

:func:`fatigue_factor` is the single-clock curve of Figure 4 (no accomplishment); it is
periodic with period ``P`` because of the restart after blocking.

**What the factor weights** (:data:`FATIGUE_WEIGHTS`, :func:`weigh_fatigue`; the controller
YAML's ``fatigue.weights``). The paper says the fatigue factor "weights the contribution of a
behaviour" (3.2):

* ``contribution`` (the paper's reading): the composition function sees the behaviour's
  motivation unchanged (``BM_i``, 0 where inactive) and its contribution times the factor
  (``f_i * C_i``). With the normalised eq. (1) a fatigued behaviour keeps its share of the
  weights but pushes towards 0, so the others' contributions steer.
* ``motivation`` (the reading of earlier versions, our choice then): the factor weights the
  motivation (effective motivation ``BM_i * f_i``) and the contribution is unchanged; a
  fatigued behaviour hands its weight over to the others and loses the "most motivated" role
  in eq. (3).

The baseline's choice between them, with the numbers, is in docs/architecture.md.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, field_validator, model_validator

from hhamr_arch.util.arrays import FloatArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "FATIGUE_WEIGHTS",
    "NO_FATIGUE",
    "FatigueClock",
    "FatigueParams",
    "FatigueSetting",
    "check_fatigue_times",
    "fall_factor",
    "fatigue_factor",
    "rise_factor",
    "weigh_fatigue",
]

#: What the fatigue factor may weight (see the module docstring).
FATIGUE_WEIGHTS: tuple[str, str] = ("contribution", "motivation")


class FatigueSetting(StrictModel):
    """A controller's fatigue switch and what the factor weights (the ``fatigue`` field).

    ``true`` / ``false`` in YAML mean ``{enabled: true|false}`` with ``weights: motivation``
    (the behaviour of earlier versions, so old controller files run as they did).

    Attributes:
        enabled: False disables every fatigue factor (the ablation; the rise is kept).
        weights: ``contribution`` (paper 3.2) or ``motivation`` (see the module docstring).

    """

    enabled: bool = True
    weights: Literal["contribution", "motivation"] = "motivation"

    @model_validator(mode="before")
    @classmethod
    def _from_bool(cls, data: Any) -> Any:
        if isinstance(data, bool):
            return {"enabled": data}
        if not isinstance(data, dict | FatigueSetting):
            raise ValueError(
                "expected true, false or {enabled: true|false, weights: contribution|motivation}"
            )
        return data


class FatigueParams(StrictModel):
    """Fatigue times of one behaviour (in a submission), in seconds of simulation time.

    Attributes:
        rise_time: Duration of the linear rise from 0 to 1 after activation (>= 0).
        fatigue_time: Time from activation at which the fall starts (>= rise_time); ``inf``
            or ``None`` means the behaviour never fatigues.
        fall_time: Duration of the linear fall from 1 to 0 (>= 0).
        block_time: Time the factor is held at 0 after the fall, before the clock restarts
            (>= 0).

    """

    rise_time: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    fatigue_time: float = Field(default=math.inf, ge=0.0)
    fall_time: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)
    block_time: float = Field(default=0.0, ge=0.0, allow_inf_nan=False)

    @field_validator("fatigue_time", mode="before")
    @classmethod
    def _none_is_inf(cls, v: Any) -> Any:
        return math.inf if v is None else v

    @field_validator("fatigue_time")
    @classmethod
    def _not_nan(cls, v: float) -> float:
        if math.isnan(v):
            raise ValueError("fatigue_time must be a number >= 0, or inf/null for no fatigue")
        return v

    @model_validator(mode="after")
    def _relations(self) -> FatigueParams:
        if self.fatigue_time < self.rise_time:
            raise ValueError(
                f"fatigue_time ({self.fatigue_time}) must be >= rise_time ({self.rise_time}): "
                "a behaviour cannot start to fatigue before it has fully risen"
            )
        if self.cycle <= 0.0:
            raise ValueError(
                "fatigue_time + fall_time + block_time must be > 0 (otherwise the behaviour "
                "would restart continuously); use fatigue_time: inf for no fatigue"
            )
        return self

    @property
    def cycle(self) -> float:
        """Period ``P = fatigue_time + fall_time + block_time`` (``inf`` without fatigue)."""
        return self.fatigue_time + self.fall_time + self.block_time

    def as_array(self) -> FloatArray:
        """Return ``[rise_time, fatigue_time, fall_time, block_time]`` as a float array."""
        return np.array(
            [self.rise_time, self.fatigue_time, self.fall_time, self.block_time], np.float64
        )


NO_FATIGUE = FatigueParams()
"""Rise immediately, never fatigue: the fatigue factor is always 1."""


def check_fatigue_times(
    rise_time: ArrayLike, fatigue_time: ArrayLike, fall_time: ArrayLike, block_time: ArrayLike
) -> None:
    """Validate fatigue times (arrays allowed, broadcast together).

    Args:
        rise_time: Rise durations.
        fatigue_time: Fatigue onset times (``inf`` = never).
        fall_time: Fall durations.
        block_time: Block durations.

    Raises:
        ValueError: Naming the violated relation, the field and the first offending value.

    """
    r, f, fa, b = np.broadcast_arrays(
        *(np.asarray(x, dtype=np.float64) for x in (rise_time, fatigue_time, fall_time, block_time))
    )
    for name, arr, inf_ok in (
        ("rise_time", r, False),
        ("fatigue_time", f, True),
        ("fall_time", fa, False),
        ("block_time", b, False),
    ):
        bad = np.isnan(arr) | (arr < 0.0) | (~np.isfinite(arr) if not inf_ok else False)
        if np.any(bad):
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            allowed = "a number >= 0 or inf" if inf_ok else "a finite number >= 0"
            raise ValueError(f"{name}{list(idx)} = {arr[idx]}: must be {allowed}")
    bad = f < r
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"fatigue_time{list(idx)} = {f[idx]} < rise_time = {r[idx]}: fatigue_time must be "
            ">= rise_time"
        )
    bad = (f + fa + b) <= 0.0
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"fatigue_time + fall_time + block_time at {list(idx)} is 0: the cycle must be > 0"
        )


def rise_factor(t: ArrayLike, rise_time: ArrayLike) -> FloatArray:
    """Rise subfactor: 0 at activation, linear to 1 at ``rise_time``, then 1.

    Args:
        t: Time since (re)activation (negative values are treated as 0).
        rise_time: Rise duration (0 = immediately 1).

    Returns:
        ``clip(t / rise_time, 0, 1)`` (1 where ``rise_time == 0``), broadcast shape.

    """
    t = np.asarray(t, dtype=np.float64)
    rt = np.asarray(rise_time, dtype=np.float64)
    pos = rt > 0.0
    x = np.divide(t, rt, out=np.ones(np.broadcast_shapes(t.shape, rt.shape)), where=pos)
    return np.clip(x, 0.0, 1.0)


def fall_factor(
    t: ArrayLike, fatigue_time: ArrayLike, fall_time: ArrayLike, block_time: ArrayLike
) -> FloatArray:
    """Fall subfactor within one cycle: 1, linear fall to 0, held at 0 while blocked.

    Args:
        t: Time since the fall clock started, ``0 <= t < P`` (larger values are taken
            modulo the cycle ``P``, see :func:`fatigue_factor`).
        fatigue_time: Onset of the fall (``inf`` = never).
        fall_time: Fall duration (0 = a step: 1 up to and including ``fatigue_time``, the
            limit of the ramp as ``fall_time -> 0``).
        block_time: Duration held at 0.

    Returns:
        The fall subfactor in ``[0, 1]``, broadcast shape.

    """
    tt = np.asarray(t, dtype=np.float64)
    f = np.asarray(fatigue_time, dtype=np.float64)
    fa = np.asarray(fall_time, dtype=np.float64)
    period = f + np.asarray(block_time, dtype=np.float64) + fa
    tc = np.mod(np.maximum(tt, 0.0), period)
    x = tc - f
    pos = fa > 0.0
    lin = np.divide(x, fa, out=np.zeros(np.broadcast_shapes(x.shape, fa.shape)), where=pos)
    ramp = np.clip(1.0 - lin, 0.0, 1.0)
    return np.where(pos, ramp, (x <= 0.0).astype(np.float64))


def fatigue_factor(
    t: ArrayLike,
    rise_time: ArrayLike,
    fatigue_time: ArrayLike,
    fall_time: ArrayLike,
    block_time: ArrayLike,
    *,
    check: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rise subfactor, fall subfactor and fatigue factor at times since activation ``t``.

    This is the curve of Figure 4 for a behaviour that never accomplishes its goal: periodic
    with period ``P = fatigue_time + fall_time + block_time``, since the clock restarts when
    the block expires (see the module docstring for the complete timeline).

    Args:
        t: Times since activation (seconds, any shape, broadcast with the parameters).
        rise_time: Rise duration.
        fatigue_time: Fall onset (``inf`` = never fatigue).
        fall_time: Fall duration.
        block_time: Block duration.
        check: Validate the times first (see :func:`check_fatigue_times`).

    Returns:
        ``(rise, fall, rise * fall)``, each of the broadcast shape.

    Examples:
        rise_time=1, fatigue_time=4, fall_time=2, block_time=1 (cycle 7): at t=0.5 rise is
        0.5; at t=5 the fall is half done (1 - (5-4)/2 = 0.5); at t=6.5 it is blocked (0);
        at t=7.5 the clock has restarted 0.5 s ago (rise 0.5).

        >>> [float(x) for x in fatigue_factor([0.5, 5.0, 6.5, 7.5], 1, 4, 2, 1)[2]]
        [0.5, 0.5, 0.0, 0.5]

    """
    if check:
        check_fatigue_times(rise_time, fatigue_time, fall_time, block_time)
    tt = np.maximum(np.asarray(t, dtype=np.float64), 0.0)
    period = (
        np.asarray(fatigue_time, dtype=np.float64)
        + np.asarray(fall_time, dtype=np.float64)
        + np.asarray(block_time, dtype=np.float64)
    )
    tc = np.mod(tt, period)
    rise = rise_factor(tc, rise_time)
    fall = fall_factor(tc, fatigue_time, fall_time, block_time)
    return rise, fall, rise * fall


class FatigueClock:
    """Fatigue bookkeeping for many (behaviour, robot) pairs at once.

    Keeps, for arrays of shape ``shape`` (``(n_behaviours, n_envs, n_robots)`` in the
    behaviour system), the activation state, the activation time, the start times of the
    rise and fall clocks and the fatigue times of every pair, and computes the subfactors at
    each tick following the lifecycle in the module docstring. All updates are array
    operations; the hot path (:meth:`update`) allocates nothing but temporaries.

    Args:
        shape: Shape of the pair arrays.

    Attributes:
        active: Which pairs are active.
        activated_at: Simulation time of the last activation (valid where active).
        rise_start: Start time of the rise clock (valid where active).
        fall_start: Start time of the fall clock (valid where active).
        params: Fatigue times ``(4, *shape)``: rise, fatigue, fall and block times.
        rise: Rise subfactor at the last :meth:`update` (valid where active).
        fall: Fall subfactor at the last :meth:`update` (valid where active).
        factor: ``rise * fall`` at the last :meth:`update`, 0 where inactive.

    """

    _HUGE = 1e300  # stands for 1 / 0 in the ramps (rise_time = 0, fall_time = 0)

    def __init__(self, shape: tuple[int, ...]):
        self.shape = shape
        self.active = np.zeros(shape, dtype=bool)
        self.activated_at = np.zeros(shape, dtype=np.float64)
        self.rise_start = np.zeros(shape, dtype=np.float64)
        self.fall_start = np.zeros(shape, dtype=np.float64)
        # table rows: rise, fatigue, fall, block times, then derived 1/rise, 1/fall, cycle
        self.table = np.zeros((7, *shape), dtype=np.float64)
        self.table[:] = self.derived_table(np.array([0.0, math.inf, 0.0, 0.0])).reshape(
            (7,) + (1,) * len(shape)
        )
        self.params = self.table[:4]
        self._inv_rise = self.table[4]
        self._inv_fall = self.table[5]
        self._period = self.table[6]
        self.rise = np.zeros(shape, dtype=np.float64)
        self.fall = np.zeros(shape, dtype=np.float64)
        self.factor = np.zeros(shape, dtype=np.float64)
        self._tmp = np.zeros(shape, dtype=np.float64)

    def reset(self) -> None:
        """Deactivate every pair."""
        self.active[:] = False
        self.rise.fill(0.0)
        self.fall.fill(0.0)
        self.factor.fill(0.0)

    def set_params(self, params: ArrayLike, where: NDArray[np.bool_] | None = None) -> None:
        """Set the fatigue times of the pairs (validated beforehand).

        Args:
            params: ``(4, *shape)`` (or broadcastable) rise, fatigue, fall and block times.
            where: Optional mask of the pairs to change (default all).

        """
        p = np.broadcast_to(np.asarray(params, dtype=np.float64), self.params.shape)
        full = self.derived_table(p)
        if where is None:
            np.copyto(self.table, full)
        else:
            np.copyto(self.table, full, where=where)

    @classmethod
    def derived_table(cls, params: ArrayLike) -> FloatArray:
        """Return the 7-row table :meth:`assign` takes, computed from fatigue times.

        Args:
            params: ``(4, ...)`` rise, fatigue, fall and block times.

        Returns:
            ``(7, ...)``: the four times, ``1 / rise_time`` and ``1 / fall_time`` (a huge
            number standing for 1/0) and the cycle ``fatigue_time + fall_time + block_time``.

        """
        p = np.asarray(params, dtype=np.float64)
        rt, ft, fa, bt = p[0], p[1], p[2], p[3]
        out = np.empty((7, *p.shape[1:]))
        out[:4] = p
        out[4] = np.where(rt > 0.0, 1.0 / np.where(rt > 0.0, rt, 1.0), cls._HUGE)
        out[5] = np.where(fa > 0.0, 1.0 / np.where(fa > 0.0, fa, 1.0), cls._HUGE)
        out[6] = ft + fa + bt
        return out

    def assign(self, index: Any, table: ArrayLike) -> None:
        """Set the fatigue times of a subset of pairs from a precomputed table.

        Args:
            index: A numpy index into the pair axes (e.g. ``(slice(None), changed_mask)``).
            table: ``derived_table(params)`` for the selected pairs, ``(7, *selected)``.

        """
        full = (slice(None), *(index if isinstance(index, tuple) else (index,)))
        self.table[full] = table

    def set_active(
        self,
        active: NDArray[np.bool_],
        time: float,
        restart: NDArray[np.bool_] | None = None,
    ) -> NDArray[np.bool_]:
        """Update which pairs are active; newly active pairs start their clocks at ``time``.

        Args:
            active: New activation mask, shape :attr:`shape`.
            time: Simulation time of the change.
            restart: Optional mask of pairs to (re)start even if they were already active
                (e.g. the robot's mission was restarted).

        Returns:
            The mask of pairs (re)activated now.

        """
        new = active & ~self.active
        if restart is not None:
            new |= active & restart
        if np.count_nonzero(new):
            self.activated_at[new] = time
            self.rise_start[new] = time
            self.fall_start[new] = time
        np.copyto(self.active, active)
        return new

    def update(self, time: float, accomplished: NDArray[np.bool_] | None = None) -> FloatArray:
        """Advance the clocks to ``time`` and compute the subfactors.

        Args:
            time: Current simulation time.
            accomplished: Optional mask of pairs whose behaviour accomplished its goal this
                tick (their fall clock restarts).

        Returns:
            The fatigue factor (:attr:`factor`), 0 where inactive.

        """
        if accomplished is not None and np.count_nonzero(accomplished):
            np.copyto(self.fall_start, time, where=accomplished)
        t_fall = np.subtract(time, self.fall_start, out=self._tmp)
        expired = t_fall >= self._period
        if np.count_nonzero(expired):
            # Restart at the instant the block expired (whole cycles skipped).
            period = self._period[expired]
            n = np.floor(t_fall[expired] / period)
            self.fall_start[expired] += n * period
            self.rise_start[expired] = self.fall_start[expired]
            t_fall = np.subtract(time, self.fall_start, out=self._tmp)
        # fall = clip(1 - (t_fall - fatigue_time) / fall_time, 0, 1)
        fall = self.fall
        np.subtract(t_fall, self.params[1], out=fall)
        fall *= self._inv_fall
        np.subtract(1.0, fall, out=fall)
        np.minimum(fall, 1.0, out=fall)
        np.maximum(fall, 0.0, out=fall)
        # rise = clip((t_rise - rise_time) / rise_time + 1, 0, 1) == clip(t_rise / rise_time)
        rise = self.rise
        np.subtract(time, self.rise_start, out=rise)
        rise -= self.params[0]
        rise *= self._inv_rise
        rise += 1.0
        np.minimum(rise, 1.0, out=rise)
        np.maximum(rise, 0.0, out=rise)
        np.multiply(rise, fall, out=self.factor)
        self.factor *= self.active
        return self.factor


def weigh_fatigue(
    weights: str,
    motivation: FloatArray,
    contributions: FloatArray,
    clock: FatigueClock,
    motivation_out: FloatArray,
    contributions_out: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Apply the clock's fatigue factor to the motivations or the contributions.

    Args:
        weights: ``contribution`` or ``motivation`` (:data:`FATIGUE_WEIGHTS`).
        motivation: ``(B, *S)`` motivations used.
        contributions: ``(B, V, *S)`` contributions.
        clock: The fatigue clock after its :meth:`FatigueClock.update` (``factor``, ``active``
            of shape ``(B, *S)``).
        motivation_out: Buffer for the effective motivations ``(B, *S)``.
        contributions_out: Buffer for the weighted contributions ``(B, V, *S)`` (used with
            ``contribution`` only).

    Returns:
        ``(effective motivations, contributions)`` for the composition function: with
        ``motivation``, ``BM * f`` and the contributions as given; with ``contribution``,
        ``BM`` where active (0 elsewhere) and ``f * C``.

    Raises:
        ValueError: For an unknown ``weights``.

    """
    if weights == "motivation":
        return np.multiply(motivation, clock.factor, out=motivation_out), contributions
    if weights != "contribution":
        raise ValueError(f"fatigue weights must be one of {list(FATIGUE_WEIGHTS)}, got {weights!r}")
    np.multiply(motivation, clock.active, out=motivation_out)
    np.multiply(contributions, clock.factor[:, None], out=contributions_out)
    return motivation_out, contributions_out

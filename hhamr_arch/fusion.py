"""Behaviour fusion: composition functions (paper section 3.2, equations 1-3).

Every function here is pure and vectorised over arrays with a *trailing behaviour axis*
``B`` and any leading axes (``(n_envs, n_robots, B)``, ``(n_envs, n_robots, n_vars, B)``...):

* ``motivation``: motivation ``BM_i`` of each behaviour, non-negative (``[0, 1]`` by
  convention; the functions do not check, the behaviour system does).
* ``contribution``: contribution ``BC_i`` of each behaviour to *one* actuator variable.
* ``participates``: optional boolean mask broadcastable to ``(..., B)``: which behaviours
  contribute to this variable. A behaviour that does not contribute to a variable takes no
  part in its fusion (its motivation and contribution are ignored), exactly as if it were
  absent.
* ``default``: the output where **no participating behaviour has positive motivation**
  (the all-zero-motivation case, where eq. (1) is 0/0). Default 0.0, which for velocity
  variables means "stop". A behaviour with motivation 0 is switched off: it takes no part,
  in every composition function.

Composition functions (one registry, :data:`COMPOSITION_FUNCTIONS`, so a submission picks
one by name):

``weighted_mean``  -- eq. (1): ``u = sum_i BM_i BC_i / sum_i BM_i``.
``composition_table`` -- eq. (3): with ``j`` the most motivated behaviour,
    ``u = sum_i BM_i BC_i c[i, j] / sum_i BM_i c[i, j]``.
``winner_take_all`` -- the contribution of the most motivated participating behaviour.
``clipped_weighted_sum`` -- ``sum_i BM_i BC_i`` (motivations as gains, as in motor-schema
    summation), clipped to ``[min(0, min_i BC_i), max(0, max_i BC_i)]``.
``softmax`` -- weights ``exp(BM_i / T)`` over the behaviours with positive motivation.

The paper leaves the comparison of composition functions to future work; these are the
candidates for that comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, Field

from hhamr_arch.errors import Issue, SpecError
from hhamr_arch.registry import Registry
from hhamr_arch.util.arrays import FloatArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "COMPOSITION_FUNCTIONS",
    "CompositionFunction",
    "FusionWorkspace",
    "TableFusion",
    "clipped_weighted_sum",
    "composition_coefficients",
    "composition_table_fusion",
    "get_composition",
    "most_motivated",
    "softmax_weighted",
    "validate_composition_table",
    "weighted_mean",
    "winner_take_all",
]


def _weights(motivation: ArrayLike, participates: ArrayLike | None) -> FloatArray:
    m = np.asarray(motivation, dtype=np.float64)
    if participates is None:
        return m
    return m * np.asarray(participates, dtype=bool)


def _masked_products(w: FloatArray, c: FloatArray) -> FloatArray:
    # w * c, with exactly 0 where w == 0 (so a behaviour that takes no part cannot leak a
    # non-finite contribution into the sum).
    return np.where(w > 0.0, w * c, 0.0)


def _finish(num: FloatArray, den: FloatArray, default: ArrayLike) -> FloatArray:
    ok = den > 0.0
    out = np.divide(num, den, out=np.zeros_like(num), where=ok)
    if ok.all():
        return out
    return np.where(ok, out, default)


def weighted_mean(
    motivation: ArrayLike,
    contribution: ArrayLike,
    participates: ArrayLike | None = None,
    *,
    default: ArrayLike = 0.0,
) -> FloatArray:
    """Fuse contributions by their motivation-weighted mean: equation (1) of the paper.

    ``u = sum_i BM_i * BC_i / sum_i BM_i`` over the participating behaviours.

    Args:
        motivation: Motivations ``BM``, shape ``(..., B)``, non-negative.
        contribution: Contributions ``BC`` to one variable, shape broadcastable with
            ``motivation``.
        participates: Which behaviours contribute to this variable, broadcastable to
            ``(..., B)``; default all.
        default: Output where the participating motivations sum to 0 (scalar or array
            broadcastable to the output).

    Returns:
        The fused value, shape ``(...)``.

    Examples:
        Two behaviours with motivations 0.2 and 0.6 proposing 1.0 and 0.0:
        ``(0.2 * 1.0 + 0.6 * 0.0) / 0.8 = 0.25``.

        >>> float(weighted_mean([0.2, 0.6], [1.0, 0.0]))
        0.25

    """
    w = _weights(motivation, participates)
    # Eq. (1) is invariant to scaling the weights: normalise by the largest one so that tiny
    # (subnormal) motivations keep full relative precision.
    top = w.max(axis=-1, keepdims=True)
    w = np.divide(w, top, out=np.zeros_like(w), where=top > 0.0)
    c = np.asarray(contribution, dtype=np.float64)
    return _finish(_masked_products(w, c).sum(axis=-1), w.sum(axis=-1), default)


def most_motivated(motivation: ArrayLike, eligible: ArrayLike | None = None) -> NDArray[np.intp]:
    """Return the index of the most motivated behaviour along the trailing axis.

    **Tie rule:** when several behaviours share the highest motivation, the one with the
    *lowest index* (declared first) wins, so declaration order is the priority. When every
    eligible motivation is 0, index of the first eligible behaviour is returned (irrelevant
    for fusion: every weight is then 0 and the output is the default).

    Args:
        motivation: Motivations, shape ``(..., B)``.
        eligible: Optional mask broadcastable to ``(..., B)`` of behaviours that may be
            selected (e.g. those active in the robot's submission); default all.

    Returns:
        Integer indices, shape ``(...)``.

    """
    m = np.asarray(motivation, dtype=np.float64)
    if eligible is not None:
        m = np.where(np.asarray(eligible, dtype=bool), m, -np.inf)
    return np.argmax(m, axis=-1)


def composition_coefficients(
    motivation: ArrayLike, table: ArrayLike, eligible: ArrayLike | None = None
) -> FloatArray:
    """Return the composition coefficients ``c[i, j]`` of eq. (3) for every behaviour ``i``.

    ``j`` is the most motivated behaviour (see :func:`most_motivated` for the tie rule)
    and the coefficients are column ``j`` of the composition table.

    Args:
        motivation: Motivations, shape ``(..., B)``.
        table: Composition table ``(B, B)`` or per-slot tables ``(..., B, B)``, where
            ``table[..., i, j]`` is the composition index of behaviour ``j`` with ``i``.
        eligible: Behaviours that may be the most motivated (see :func:`most_motivated`).

    Returns:
        Coefficients ``c[..., i, j]`` for ``i`` in ``range(B)``, shape ``(..., B)``.

    """
    m = np.asarray(motivation, dtype=np.float64)
    tab = np.asarray(table, dtype=np.float64)
    j = most_motivated(m, eligible)
    lead = np.broadcast_shapes(m.shape[:-1], tab.shape[:-2])
    tab = np.broadcast_to(tab, (*lead, *tab.shape[-2:]))
    jj = np.broadcast_to(j, lead)[..., None, None]
    return np.take_along_axis(tab, jj, axis=-1)[..., 0]


def composition_table_fusion(
    motivation: ArrayLike,
    contribution: ArrayLike,
    table: ArrayLike,
    participates: ArrayLike | None = None,
    *,
    default: ArrayLike = 0.0,
    eligible: ArrayLike | None = None,
) -> FloatArray:
    """Fuse with a composition table for disjoint behaviours: equation (3) of the paper.

    ``u = sum_i BM_i BC_i c[i, j] / sum_i BM_i c[i, j]`` where ``j`` is the most motivated
    behaviour and ``c[i, j] = table[i, j]`` is the composition index of behaviour ``j`` with
    behaviour ``i`` (1 on the diagonal, 0 for disjoint behaviours, partial values in
    between). The coefficients come from column ``j`` of the table.

    ``j`` is chosen among *all* (eligible) behaviours, whether or not they contribute to this
    variable: disjointness is a property of behaviours, not of variables. So a dominant
    gripping behaviour that is disjoint with displacement (coefficient 0) stops the wheels
    even though it does not set a velocity: no participant is left and the output is
    ``default``. **Tie rule:** equal top motivations are resolved in favour of the lowest
    behaviour index (the behaviour declared first).

    This is the trailing-axis form of :class:`TableFusion`, the one implementation of
    eq. (3) (the behaviour system runs the same code on its behaviour-major buffers).

    Args:
        motivation: Motivations, shape ``(..., B)``, non-negative.
        contribution: Contributions to one variable, broadcastable with ``motivation``.
        table: Composition table ``(B, B)`` or per-slot ``(..., B, B)``.
        participates: Which behaviours contribute to this variable, broadcastable to
            ``(..., B)``; default all.
        default: Output where no participating behaviour has positive weight.
        eligible: Behaviours that may be the most motivated; default all.

    Returns:
        The fused value, shape ``(...)``.

    Examples:
        Behaviours A (m=0.9, c=1.0) and B (m=0.5, c=-1.0), disjoint (c[B, A] = 0): A is the
        most motivated, B's coefficient is 0, so ``u = 0.9 * 1.0 / 0.9 = 1.0``.

        >>> float(composition_table_fusion([0.9, 0.5], [1.0, -1.0], [[1, 0], [0, 1]]))
        1.0

    """
    m = np.asarray(motivation, dtype=np.float64)
    tab = np.asarray(table, dtype=np.float64)
    j = most_motivated(m, eligible)
    w = _weights(m, participates)
    c = np.asarray(contribution, dtype=np.float64)
    lead = np.broadcast_shapes(w.shape[:-1], c.shape[:-1], tab.shape[:-2])
    nb = w.shape[-1]
    n = math.prod(lead)
    # behaviour-major, one slot (table) per element: columns[i, k, j] = table_k[i, j]
    columns = np.broadcast_to(tab, (*lead, nb, nb)).reshape(n, nb, nb).transpose(1, 0, 2)
    w_bm = np.broadcast_to(w, (*lead, nb)).reshape(n, nb).T
    # a behaviour that takes no part cannot leak a non-finite contribution into the sum
    c_bm = np.where(w_bm > 0.0, np.broadcast_to(c, (*lead, nb)).reshape(n, nb).T, 0.0)
    fusion = TableFusion(columns, np.ones((1, nb)), np.zeros(1), trivial=False)
    work = fusion.workspace((n,))
    out = np.empty((1, n))
    fusion.fuse(
        np.ascontiguousarray(w_bm),
        c_bm[:, None, :],
        np.arange(n),
        np.broadcast_to(j, lead).reshape(n),
        out,
        work,
    )
    res = out[0].reshape(lead)
    ok = work.ok[0].reshape(lead)
    return res if ok.all() else np.where(ok, res, default)


@dataclass(frozen=True)
class FusionWorkspace:
    """Buffers of :meth:`TableFusion.fuse` for one batch shape ``S`` (reused every tick).

    Attributes:
        wc: ``(B, V, *S)`` weighted contributions.
        num: ``(V, *S)`` numerators.
        den: ``(V, *S)`` denominators.
        ok: ``(V, *S)`` where the denominator is positive.

    """

    wc: FloatArray
    num: FloatArray
    den: FloatArray
    ok: NDArray[np.bool_]


class TableFusion:
    """Equation (3) (and eq. (1), its all-ones-table case) for behaviour-major arrays.

    The one implementation of eq. (3): :func:`composition_table_fusion` calls it on
    trailing-axis inputs, and :class:`hhamr_arch.individual.BehaviourSystem` on its
    ``(B, n_envs, n_robots)`` buffers, with one table per submission ("slot") and every
    actuator variable fused in one reduction. For robot ``k`` in slot ``g_k`` with most
    motivated behaviour ``j_k``, the weight of behaviour ``i`` is
    ``w_i = BM_i * columns[i, g_k, j_k]`` and variable ``v`` is
    ``sum_i w_i BC_iv / sum_i w_i p_vi`` (``p``: participation), or ``default_v`` where that
    denominator is not positive.

    Our choice (speed, measured by ``hhamr bench arch``): the layout is behaviour-major so
    that behaviours write contiguous rows and the gather of the coefficients is one fancy
    index; the denominator of every variable is one matrix product with the participation.
    Contributions of behaviours that do not take part must be 0 and every contribution
    finite (the behaviour system guarantees both; :func:`composition_table_fusion` zeroes
    them).

    Args:
        columns: ``(B, G, B)`` with ``columns[i, g, j] = table_g[i, j]`` (0 for behaviours
            outside slot ``g``).
        participation_t: ``(V, B)`` 1.0 where behaviour ``i`` contributes to variable ``v``.
        default: ``(V,)`` output where no participating behaviour has positive weight.
        trivial: Every table is all ones over its members (eq. 1): skip the coefficients
            (the weights of behaviours outside a slot must then be 0 already).

    """

    def __init__(
        self,
        columns: ArrayLike,
        participation_t: ArrayLike,
        default: ArrayLike,
        *,
        trivial: bool,
    ):
        self.columns = np.asarray(columns, dtype=np.float64)
        self.participation_t = np.asarray(participation_t, dtype=np.float64)
        self.default = np.asarray(default, dtype=np.float64)
        self.trivial = trivial

    def workspace(self, shape: tuple[int, ...]) -> FusionWorkspace:
        """Allocate the buffers of :meth:`fuse` for batch shape ``shape``.

        Args:
            shape: The batch shape ``S``, e.g. ``(n_envs, n_robots)``.

        Returns:
            The buffers.

        """
        nb, nv = self.columns.shape[0], self.participation_t.shape[0]
        return FusionWorkspace(
            wc=np.zeros((nb, nv, *shape)),
            num=np.zeros((nv, *shape)),
            den=np.zeros((nv, *shape)),
            ok=np.zeros((nv, *shape), dtype=bool),
        )

    def fuse(
        self,
        motivation: FloatArray,
        contribution: FloatArray,
        slot: NDArray[np.integer[Any]],
        most: NDArray[np.integer[Any]],
        out: FloatArray,
        work: FusionWorkspace,
    ) -> FloatArray:
        """Fuse every variable of every element of the batch (eq. 3).

        Args:
            motivation: ``(B, *S)`` motivations (effective: x fatigue x active).
            contribution: ``(B, V, *S)`` contributions (0 where a behaviour takes no part).
            slot: ``(*S)`` table (submission) of each element.
            most: ``(*S)`` most motivated behaviour of each element (column ``j`` of eq. 3).
            out: ``(V, *S)`` receives the fused values.
            work: Buffers from :meth:`workspace` for this shape.

        Returns:
            ``out``.

        """
        nb = motivation.shape[0]
        if self.trivial:
            w = motivation
        else:
            coef = self.columns[:, slot, most]  # (B, *S)
            w = np.multiply(motivation, coef, out=coef)
        wc = np.multiply(w[:, None], contribution, out=work.wc)
        num = np.add.reduce(wc, axis=0, out=work.num)
        den = np.matmul(self.participation_t, w.reshape(nb, -1)).reshape(work.den.shape)
        ok = np.greater(den, 0.0, out=work.ok)
        np.divide(num, den, out=out, where=ok)
        if np.count_nonzero(ok) != ok.size:
            np.copyto(out, self.default.reshape(-1, *([1] * (out.ndim - 1))), where=~ok)
        return out


def winner_take_all(
    motivation: ArrayLike,
    contribution: ArrayLike,
    participates: ArrayLike | None = None,
    *,
    default: ArrayLike = 0.0,
) -> FloatArray:
    """Take the contribution of the most motivated participating behaviour (arbitration).

    Ties go to the lowest behaviour index. If no participating behaviour has positive
    motivation the output is ``default``.

    Args:
        motivation: Motivations, shape ``(..., B)``.
        contribution: Contributions, broadcastable with ``motivation``.
        participates: Which behaviours contribute to this variable.
        default: Output where no participating behaviour has positive motivation.

    Returns:
        The fused value, shape ``(...)``.

    """
    w = _weights(motivation, participates)
    c = np.broadcast_to(np.asarray(contribution, dtype=np.float64), w.shape)
    j = np.argmax(w, axis=-1)[..., None]
    best = np.take_along_axis(w, j, axis=-1)[..., 0]
    val = np.take_along_axis(c, j, axis=-1)[..., 0]
    return np.where(best > 0.0, val, default)


def clipped_weighted_sum(
    motivation: ArrayLike,
    contribution: ArrayLike,
    participates: ArrayLike | None = None,
    *,
    default: ArrayLike = 0.0,
) -> FloatArray:
    """Sum the motivation-weighted contributions, clipped to the contributions' range.

    ``u = clip(sum_i BM_i BC_i, min(0, min_i BC_i), max(0, max_i BC_i))`` over the
    participating behaviours with positive motivation: motivations act as gains (motor-schema
    summation) and the output never goes beyond the most extreme contribution, hence never
    beyond the actuator range the behaviours respect. Unlike eq. (1) it is not normalised:
    a weakly motivated behaviour produces a proportionally weak output.

    Args:
        motivation: Motivations, shape ``(..., B)``.
        contribution: Contributions, broadcastable with ``motivation``.
        participates: Which behaviours contribute to this variable.
        default: Output where no participating behaviour has positive motivation.

    Returns:
        The fused value, shape ``(...)``.

    """
    w = _weights(motivation, participates)
    c = np.broadcast_to(np.asarray(contribution, dtype=np.float64), w.shape)
    on = w > 0.0
    s = _masked_products(w, c).sum(axis=-1)
    hi = np.maximum(np.where(on, c, 0.0).max(axis=-1), 0.0)
    lo = np.minimum(np.where(on, c, 0.0).min(axis=-1), 0.0)
    return np.where(on.any(axis=-1), np.clip(s, lo, hi), default)


def softmax_weighted(
    motivation: ArrayLike,
    contribution: ArrayLike,
    participates: ArrayLike | None = None,
    *,
    temperature: float = 0.1,
    default: ArrayLike = 0.0,
) -> FloatArray:
    """Average contributions with softmax weights ``exp(BM_i / T)``.

    Only participating behaviours with positive motivation take part (motivation 0 means
    switched off, as in the other functions). As ``T -> 0`` this tends to winner-take-all,
    as ``T -> inf`` to the plain mean of the motivated behaviours.

    Args:
        motivation: Motivations, shape ``(..., B)``.
        contribution: Contributions, broadcastable with ``motivation``.
        participates: Which behaviours contribute to this variable.
        temperature: Softmax temperature ``T > 0`` (in motivation units).
        default: Output where no participating behaviour has positive motivation.

    Returns:
        The fused value, shape ``(...)``.

    Raises:
        ValueError: If ``temperature`` is not positive.

    """
    if not temperature > 0.0:
        raise ValueError(f"softmax temperature must be > 0, got {temperature}")
    w = _weights(motivation, participates)
    on = w > 0.0
    z = np.where(on, w / temperature, -np.inf)
    zmax = z.max(axis=-1, keepdims=True)
    e = np.exp(z - np.where(np.isfinite(zmax), zmax, 0.0))
    c = np.asarray(contribution, dtype=np.float64)
    return _finish(_masked_products(e, c).sum(axis=-1), e.sum(axis=-1), default)


# ------------------------------------------------------------------------------- registry


class _NoParams(StrictModel):
    """A composition function without parameters."""


class SoftmaxParams(StrictModel):
    """Parameters of the ``softmax`` composition function.

    Attributes:
        temperature: Softmax temperature (> 0), in motivation units.

    """

    temperature: float = Field(default=0.1, gt=0.0)


@dataclass(frozen=True)
class CompositionFunction:
    """A registered composition function.

    Attributes:
        name: Registered name.
        fn: The function ``fn(motivation, contribution, participates, *, default, **params)``;
            for table-based functions also ``table=`` and ``eligible=``.
        params_model: Pydantic model of the extra parameters (e.g. softmax temperature).
        uses_table: Whether the function needs the submission's composition table.
        description: One-line description.

    """

    name: str
    fn: Callable[..., FloatArray]
    params_model: type[BaseModel]
    uses_table: bool
    description: str

    def __call__(
        self,
        motivation: ArrayLike,
        contribution: ArrayLike,
        participates: ArrayLike | None = None,
        *,
        table: ArrayLike | None = None,
        default: ArrayLike = 0.0,
        eligible: ArrayLike | None = None,
        **params: Any,
    ) -> FloatArray:
        """Apply the function (uniform calling convention for every composition function).

        Args:
            motivation: Motivations ``(..., B)``.
            contribution: Contributions ``(..., B)``.
            participates: Participation mask.
            table: Composition table (required when :attr:`uses_table`, ignored otherwise).
            default: Output for the all-zero-motivation case.
            eligible: Behaviours that may be the most motivated (table functions only).
            **params: Extra parameters (validated against :attr:`params_model`).

        Returns:
            The fused value ``(...)``.

        Raises:
            ValueError: If a table is required but missing.

        """
        if self.uses_table:
            if table is None:
                raise ValueError(f"composition function '{self.name}' needs a table")
            return self.fn(
                motivation, contribution, table, participates, default=default, eligible=eligible
            )
        return self.fn(motivation, contribution, participates, default=default, **params)


COMPOSITION_FUNCTIONS: Registry[CompositionFunction] = Registry("composition function")
"""Composition functions by name: ``weighted_mean`` (eq. 1), ``composition_table`` (eq. 3),
``winner_take_all``, ``clipped_weighted_sum``, ``softmax``."""

for _cf in (
    CompositionFunction(
        "weighted_mean", weighted_mean, _NoParams, False, "Equation (1): weighted mean."
    ),
    CompositionFunction(
        "composition_table",
        composition_table_fusion,
        _NoParams,
        True,
        "Equation (3): weighted mean with the composition table column of the top behaviour.",
    ),
    CompositionFunction(
        "winner_take_all", winner_take_all, _NoParams, False, "Most motivated behaviour wins."
    ),
    CompositionFunction(
        "clipped_weighted_sum",
        clipped_weighted_sum,
        _NoParams,
        False,
        "Motivation-weighted sum clipped to the contributions' range.",
    ),
    CompositionFunction(
        "softmax", softmax_weighted, SoftmaxParams, False, "Softmax-weighted mean."
    ),
):
    COMPOSITION_FUNCTIONS.add(_cf.name, _cf)


def get_composition(name: str) -> CompositionFunction:
    """Look up a composition function by name.

    Args:
        name: One of :data:`COMPOSITION_FUNCTIONS` (``weighted_mean``, ``composition_table``,
            ``winner_take_all``, ``clipped_weighted_sum``, ``softmax``).

    Returns:
        The registered function.

    Raises:
        UnknownNameError: For an unknown name; the message lists the known ones.

    """
    return COMPOSITION_FUNCTIONS.get(name)


def validate_composition_table(
    table: ArrayLike | Sequence[Sequence[float]], behaviour_names: Sequence[str]
) -> FloatArray:
    """Check a composition table against a submission's behaviours.

    Rules (paper eq. 2): square, one row and one column per behaviour (in the submission's
    order), finite entries in ``[0, 1]``, 1 on the diagonal (a behaviour composes fully with
    itself). The table need not be symmetric (``c[i, j]`` and ``c[j, i]`` may differ).

    Args:
        table: The table, ``table[i][j]`` = composition index of behaviour ``j`` with ``i``.
        behaviour_names: The submission's behaviours, in order.

    Returns:
        The table as a float array ``(B, B)``.

    Raises:
        SpecError: Naming every offending entry as ``table[i][j]`` with its row and column
            behaviour names and its value.

    """
    names = list(behaviour_names)
    n = len(names)
    try:
        seq: Any = table
        rows = [list(r) for r in seq]
    except TypeError:
        raise SpecError(
            Issue("table", f"must be a list of {n} rows of {n} numbers (behaviours {names})")
        ) from None
    issues: list[Issue] = []
    if len(rows) != n:
        issues.append(
            Issue("table", f"has {len(rows)} rows but the submission has {n} behaviours {names}")
        )
    for i, row in enumerate(rows):
        if len(row) != n:
            issues.append(
                Issue(
                    f"table[{i}]",
                    f"row {i} has {len(row)} entries but the submission has {n} behaviours {names}",
                )
            )
    if issues:
        raise SpecError(issues)
    try:
        arr = np.asarray(rows, dtype=np.float64).reshape(n, n)
    except (TypeError, ValueError):
        raise SpecError(Issue("table", "entries must be numbers in [0, 1]")) from None
    for i in range(n):
        for j in range(n):
            v = arr[i, j]
            where = f"table[{i}][{j}]"
            who = f"(row '{names[i]}', column '{names[j]}')"
            if not np.isfinite(v) or v < 0.0 or v > 1.0:
                issues.append(Issue(where, f"{who} = {v}: composition indices must be in [0, 1]"))
            elif i == j and v != 1.0:
                issues.append(
                    Issue(
                        where,
                        f"{who} = {v}: the diagonal must be 1 (a behaviour composes fully "
                        "with itself)",
                    )
                )
    if issues:
        raise SpecError(issues)
    return arr

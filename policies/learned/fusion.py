"""Learned fusion: a policy gives the fusion weights of every actuator variable.

The paper fuses the contributions of a submission's active behaviours by their motivations,
eq. (1), or with a composition table, eq. (3): with ``j`` the most motivated behaviour,
``u_v = sum_i BM_i c[i, j] BC_iv / sum_i BM_i c[i, j]`` over the behaviours that contribute to
variable ``v``. Both are a **weighted sum of contributions with weights that are non-negative
and sum to 1 per variable** (eq. 1's form), and differ only in how the weights are made. Here
the weights come from a policy instead (the study's "learned fusion, literally"): the
behaviours still compute their motivations and contributions, fatigue still weighs them, the
missions, submissions and transitions still run; only the composition function of eq. (3) is
replaced.

**The fusion interface** (this module), for ``E`` envs, ``R`` robots, ``V`` actuator
variables and ``B`` behaviours (axis order ``(E, R, V, B)``):

* :func:`fusion_mask`: behaviour ``i`` may weigh in variable ``v`` of a robot where it is
  active in the robot's submission and contributes to ``v`` (``participation``); every other
  weight is exactly 0.
* :func:`masked_softmax`: weights from logits, ``w_iv = exp(z_iv) / sum_k exp(z_kv)`` over the
  masked-in behaviours; a logit of ``-inf`` is a weight of exactly 0, and a variable with no
  finite masked-in logit has no weight at all.
* :func:`fuse`: ``u_v = sum_i w_iv BC_iv``, or the variable's default (0: stop, as eq. 3's
  all-zero-motivation case) where a variable has no weight.
* :func:`handcrafted_weights`: the weights eq. (3) computes on the same tick,
  ``W_iv = BM_i c[i, j] p_iv / sum_k BM_k c[k, j] p_kv`` (``BM``: the effective motivation,
  motivation x fatigue); their logarithms through :func:`masked_softmax` and :func:`fuse` give
  eq. (3)'s output to float tolerance (the control ``handcrafted-via-fusion``, tested).

:class:`FusionInterface` binds these to a :class:`~policies.baseline.BaselineController`: after
the controller's ``decide`` (the behaviour system's tick, which also computes eq. 3's output,
kept for comparison), it builds the policy's observation (:class:`FusionFeatures`), turns a
policy's action into logits, weights and the env action (the controller's own actuation
module: speeds over each robot's limits, clipped; grip above 0.5 closes).

**The paper's, or ours.** The weighted sum of contributions with normalised weights is eq. (1)'s
form; using the submission's behaviours and each behaviour's variables is the paper's (3.2).
Ours: that a policy gives the weights, the masked softmax, the two action modes, the logit
scale and the residual floor, and the observation. *Softmax, not a normalised softplus*: with
logits the weights depend only on logit differences (adding a constant to one variable's
logits changes nothing), ``-inf`` expresses an exact 0 so the hand-crafted weights, zeros
included, pass through the very same mapping (what the control needs), and in ``residual``
mode the logits are additive corrections to the log of eq. (3)'s weights, the usual residual
parametrisation of a mixture's gate; a normalised softplus has neither an exact 0 nor that
additive reading.

**Modes** (``mode``; action ``a`` in ``[-1, 1]`` per variable and behaviour, the normalised
form SB3's Gaussian policies expect):

* ``residual`` (default): ``z = log(W + floor) + logit_scale * a``. Action 0 gives weights
  ``(W + floor) / (1 + k floor)`` (``k`` masked-in behaviours), within about ``k * floor`` of
  eq. (3)'s (0.1 % per behaviour with the default floor ``1e-3``), so training starts at the
  baseline; the floor lets the policy switch on a behaviour eq. (3) gives no weight (a gain
  on eq. 3's weights could not: the issue's complaint about multiplicative residuals): at
  ``logit_scale`` 6 a weight ratio of up to ``e^6 floor`` (about 0.4) to a behaviour of
  weight 1, and up to ``e^12 floor`` (about 160) when the policy also lowers that one.
* ``softmax``: ``z = logit_scale * a``, the weights from scratch (action 0: the plain mean of
  the masked-in contributions).

The submissions must fuse with ``weighted_mean`` or ``composition_table`` (eq. 1 and eq. 3,
the shipped controllers'); another composition function has no eq. (3) weights to start from
or to compare with, and is refused with a message naming the submission.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from policies.learned.features import BeliefFeatures, Feature

__all__ = [
    "DEFAULT_FLOOR",
    "DEFAULT_LOGIT_SCALE",
    "FusionFeatures",
    "FusionInputs",
    "FusionInterface",
    "FusionMode",
    "check_weights",
    "fuse",
    "fusion_mask",
    "handcrafted_weights",
    "masked_softmax",
    "parse_fusion_mode",
]

#: Logit per unit of action (our choice: ``e^12`` between the extreme weights of one variable
#: in ``softmax`` mode, a behaviour can be switched off in practice).
DEFAULT_LOGIT_SCALE = 6.0
#: Weight added to eq. (3)'s before the logarithm in ``residual`` mode (our choice, see the
#: module docstring).
DEFAULT_FLOOR = 1.0e-3
#: Bound of the scaled contributions in the observation (speeds over the robot's limits).
_CONTRIBUTION_BOUND = 10.0


class FusionMode(StrEnum):
    """What the learned action is (see the module docstring).

    Attributes:
        RESIDUAL: Corrections to the logarithm of eq. (3)'s weights.
        SOFTMAX: The logits themselves.

    """

    RESIDUAL = "residual"
    SOFTMAX = "softmax"


def parse_fusion_mode(mode: str | FusionMode) -> FusionMode:
    """Return the :class:`FusionMode` for ``mode``.

    Raises:
        ValueError: For an unknown mode (names the field ``mode`` and the allowed values).

    """
    try:
        return FusionMode(mode)
    except ValueError:
        raise ValueError(
            f"mode must be one of {[m.value for m in FusionMode]}, got {mode!r}"
        ) from None


# ------------------------------------------------------------------------------ the interface


def fusion_mask(active: ArrayLike, participation: ArrayLike) -> NDArray[np.bool_]:
    """Return ``(..., V, B)``: behaviour active in the submission and contributing to ``v``.

    Args:
        active: ``(..., B)`` behaviours active in each robot's submission.
        participation: ``(B, V)`` behaviour ``i`` contributes to variable ``v``.

    """
    a = np.asarray(active, dtype=bool)
    p = np.asarray(participation, dtype=bool)
    out: NDArray[np.bool_] = a[..., None, :] & p.T
    return out


def masked_softmax(logits: ArrayLike, mask: ArrayLike) -> NDArray[np.float64]:
    """Return the fusion weights: a softmax over the masked-in behaviours of each variable.

    Args:
        logits: ``(..., V, B)`` logits; finite, or ``-inf`` for a weight of exactly 0.
        mask: ``(..., V, B)`` behaviours that may weigh (:func:`fusion_mask`); the others get 0.

    Returns:
        ``(..., V, B)`` weights: non-negative, 0 outside the mask, summing to 1 over ``B`` for
        every variable with a finite masked-in logit and to 0 for the others.

    Raises:
        ValueError: For a NaN or ``+inf`` logit.

    """
    z = np.asarray(logits, dtype=np.float64)
    if np.isnan(z).any() or np.isposinf(z).any():
        raise ValueError("fusion logits must be finite or -inf (a weight of 0); got NaN or +inf")
    m = np.broadcast_to(np.asarray(mask, dtype=bool), z.shape)
    z = np.where(m, z, -np.inf)
    top = z.max(axis=-1, keepdims=True)
    e = np.exp(z - np.where(np.isfinite(top), top, 0.0))
    total = e.sum(axis=-1, keepdims=True)
    out: NDArray[np.float64] = np.divide(e, total, out=np.zeros_like(e), where=total > 0.0)
    return out


def fuse(weights: ArrayLike, contributions: ArrayLike, default: ArrayLike) -> NDArray[np.float64]:
    """Fuse the contributions with the given weights: ``u_v = sum_i w_iv BC_iv`` (eq. 1's form).

    Args:
        weights: ``(..., V, B)`` weights (:func:`masked_softmax`).
        contributions: ``(..., V, B)`` contributions.
        default: ``(V,)`` output of a variable without weight (eq. 3's all-zero case).

    Returns:
        ``(..., V)`` fused actuator variables.

    """
    w = np.asarray(weights, dtype=np.float64)
    c = np.asarray(contributions, dtype=np.float64)
    u = np.where(w > 0.0, w * c, 0.0).sum(axis=-1)
    out: NDArray[np.float64] = np.where(w.sum(axis=-1) > 0.0, u, default)
    return out


def check_weights(weights: ArrayLike, mask: ArrayLike, *, atol: float = 1e-9) -> None:
    """Raise unless ``weights`` are valid fusion weights for ``mask``.

    Valid: finite, non-negative, 0 outside the mask, summing to 1 (within ``atol``) or to 0
    over the behaviours of every variable.

    Raises:
        ValueError: Saying which rule fails and where (the first offending index).

    """
    w = np.asarray(weights, dtype=np.float64)
    m = np.broadcast_to(np.asarray(mask, dtype=bool), w.shape)
    checks = (
        (~np.isfinite(w), "not finite"),
        (w < 0.0, "negative"),
        (
            (w != 0.0) & ~m,
            "non-zero for a behaviour outside the mask (inactive, or not "
            "contributing to the variable)",
        ),
    )
    for bad, what in checks:
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            raise ValueError(f"fusion weights: entry {where} is {what}: {w[where]}")
    s = w.sum(axis=-1)
    bad = (np.abs(s - 1.0) > atol) & (s != 0.0)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"fusion weights of variable {where} sum to {s[where]}, not to 1 (or 0: no weight)"
        )


def _check_table_kinds(system: Any) -> None:
    """Refuse a behaviour system with a submission fused by a non-table composition function."""
    from hhamr_arch.structure import TABLE_KINDS

    other = [s for s in system.submissions if s.composition not in TABLE_KINDS]
    if other:
        named = ", ".join(f"{s.name!r} ({s.composition})" for s in other)
        raise ValueError(
            f"learned fusion replaces eq. (3) and starts from its weights: every submission "
            f"must have composition {' or '.join(TABLE_KINDS)}, but {named} do not; set their "
            "composition field to composition_table (or weighted_mean)"
        )


def handcrafted_weights(system: Any) -> NDArray[np.float64]:
    """Return ``(E, R, V, B)``: the weights eq. (3) used in the system's last tick.

    ``W_iv = BM_i c[i, j] p_iv / sum_k BM_k c[k, j] p_kv`` with ``BM`` the effective motivation
    (motivation x fatigue x active), ``c`` the robot's submission's composition table, ``j``
    its most motivated behaviour and ``p`` the participation; 0 for a variable whose
    denominator is 0 (eq. 3 outputs the default there).

    Args:
        system: A :class:`~hhamr_arch.individual.BehaviourSystem` after a tick.

    Raises:
        ValueError: If a submission uses another composition function.

    """
    _check_table_kinds(system)
    info = system.info
    m = np.asarray(info.effective_motivation, dtype=np.float64)  # (E, R, B)
    cols = system.structure.table_fusion.columns  # (B, G, B): cols[i, g, j] = table_g[i, j]
    coef = np.moveaxis(cols[:, info.submission, info.most_motivated], 0, -1)  # (E, R, B)
    w = (m * coef)[..., None, :] * np.asarray(system.participation, dtype=np.float64).T
    den = w.sum(axis=-1, keepdims=True)
    out: NDArray[np.float64] = np.divide(w, den, out=np.zeros_like(w), where=den > 0.0)
    return out


# ------------------------------------------------------------------------------ the observation


@dataclass(frozen=True)
class FusionInputs:
    """What the fusion of one tick works on (after the controller's ``decide``).

    Attributes:
        mask: ``(E, R, V, B)`` :func:`fusion_mask` of the tick.
        contributions: ``(E, R, V, B)`` the contributions eq. (3) fused (with
            ``fatigue_weights: contribution``, times the fatigue factor).
        handcrafted: ``(E, R, V, B)`` eq. (3)'s weights (:func:`handcrafted_weights`).
        handcrafted_outputs: ``(E, R, V)`` eq. (3)'s fused variables of the tick.
        active: ``(E, R, B)`` active behaviours.
        motivation: ``(E, R, B)`` motivations used (before fatigue).
        fatigue: ``(E, R, B)`` fatigue factors (0 where inactive).
        effective_motivation: ``(E, R, B)`` motivation x fatigue x active.

    """

    mask: NDArray[np.bool_]
    contributions: NDArray[np.float64]
    handcrafted: NDArray[np.float64]
    handcrafted_outputs: NDArray[np.float64]
    active: NDArray[np.bool_]
    motivation: NDArray[np.float64]
    fatigue: NDArray[np.float64]
    effective_motivation: NDArray[np.float64]

    @classmethod
    def of(cls, system: Any) -> FusionInputs:
        """Read the inputs of the system's last tick (copies: the next tick overwrites)."""
        info = system.info
        active = np.array(info.active, dtype=bool)
        fatigue = np.array(info.fatigue, dtype=np.float64)
        contrib = np.array(info.contributions, dtype=np.float64)  # (E, R, V, B)
        if system.fatigue_weights == "contribution":  # as hhamr_arch.fatigue.weigh_fatigue
            contrib = contrib * fatigue[..., None, :]
        return cls(
            mask=fusion_mask(active, system.participation),
            contributions=contrib,
            handcrafted=handcrafted_weights(system),
            handcrafted_outputs=np.array(info.outputs, dtype=np.float64),
            active=active,
            motivation=np.array(info.motivation, dtype=np.float64),
            fatigue=fatigue,
            effective_motivation=np.array(info.effective_motivation, dtype=np.float64),
        )


class FusionFeatures:
    """The fusion policy's observation of every robot: belief state, then every behaviour.

    ``D = D_belief + B (4 + 2 V)`` float32 entries per robot: the belief state of
    :class:`~policies.learned.features.BeliefFeatures` (the learned motivations' observation,
    69 + S + M entries), then for every behaviour ``b`` (global order) and variable ``v``:

    ===================================  =====  ============================================
    entry                                units  meaning
    ===================================  =====  ============================================
    ``<b>_active``                       0/1    active in the robot's submission
    ``<b>_motivation``                   1      motivation used (before fatigue)
    ``<b>_fatigue``                      1      fatigue factor (0 where inactive)
    ``<b>_effective_motivation``         1      motivation x fatigue: eq. (3)'s weight base
    ``<b>_<v>_contribution``             1      contribution to ``v``; speeds over the robot's
                                                limits (``v``: top speed, ``w``: turn rate)
    ``<b>_<v>_weight``                   1      eq. (3)'s weight of ``b`` in ``v`` this tick
    ===================================  =====  ============================================

    Eq. (3)'s weights are in the observation so that a residual policy sees the base decision
    it corrects (residual policy learning feeds the base action in; our choice).

    Args:
        controller: The baseline controller (after a ``decide``).

    """

    def __init__(self, controller: Any) -> None:
        self.belief = BeliefFeatures(controller)
        system = controller.system
        self.behaviours = tuple(system.behaviour_names)
        self.variables = tuple(system.variable_names)
        b, v = len(self.behaviours), len(self.variables)
        extra: list[Feature] = []
        for name in self.behaviours:
            extra += [
                Feature(f"{name}_active", f"1 while {name!r} is active", "1", 0.0, 1.0),
                Feature(f"{name}_motivation", f"motivation of {name!r} used", "1", 0.0, 1.0),
                Feature(f"{name}_fatigue", f"fatigue factor of {name!r}", "1", 0.0, 1.0),
                Feature(
                    f"{name}_effective_motivation",
                    f"motivation x fatigue of {name!r}",
                    "1",
                    0.0,
                    1.0,
                ),
            ]
            for var in self.variables:
                extra.append(
                    Feature(
                        f"{name}_{var}_contribution",
                        f"contribution of {name!r} to {var!r} (speeds over the robot's limits)",
                        "1",
                        -_CONTRIBUTION_BOUND,
                        _CONTRIBUTION_BOUND,
                    )
                )
            for var in self.variables:
                extra.append(
                    Feature(
                        f"{name}_{var}_weight",
                        f"eq. (3)'s weight of {name!r} in {var!r}",
                        "1",
                        0.0,
                        1.0,
                    )
                )
        self.features = [*self.belief.features, *extra]
        self.dim = len(self.features)
        self.low = np.array([f.low for f in self.features], dtype=np.float32)
        self.high = np.array([f.high for f in self.features], dtype=np.float32)
        scale = np.ones((controller.n_robots, v))
        index = dict(system.variable_index)
        if "v" in index:
            scale[:, index["v"]] = controller.actuation.inv_speed
        if "w" in index:
            scale[:, index["w"]] = controller.actuation.inv_turn
        self._scale = scale  # (R, V)
        self._b, self._v = b, v

    @property
    def names(self) -> tuple[str, ...]:
        """Entry names, in order."""
        return tuple(f.name for f in self.features)

    def __call__(self, inputs: FusionInputs) -> NDArray[np.float32]:
        """Return ``(E, R, D)`` float32 observations of the tick of ``inputs``."""
        head = self.belief()
        e, r = head.shape[:2]
        c = inputs.contributions * self._scale[None, :, :, None]  # (E, R, V, B)
        per = np.concatenate(
            [
                inputs.active[..., None].astype(np.float64),
                inputs.motivation[..., None],
                inputs.fatigue[..., None],
                inputs.effective_motivation[..., None],
                np.moveaxis(c, -2, -1),  # (E, R, B, V)
                np.moveaxis(inputs.handcrafted, -2, -1),
            ],
            axis=-1,
        )  # (E, R, B, 4 + 2V)
        out = np.concatenate([head, per.reshape(e, r, -1).astype(np.float32)], axis=-1)
        return np.clip(out, self.low, self.high)


class FusionInterface:
    """The learned-fusion interface of a baseline controller (see the module docstring).

    Per tick, after the controller's ``perceive`` and ``decide``: :meth:`inputs`, then
    :meth:`observe` for the policy, then :meth:`actions` from the policy's normalised action
    (or :meth:`fused_actions` from logits, the control's way in).

    Args:
        controller: A :class:`~policies.baseline.BaselineController`.
        mode: ``residual`` or ``softmax`` (:class:`FusionMode`).
        logit_scale: Logit per unit of action (> 0).
        floor: Weight added to eq. (3)'s before the logarithm in residual mode (> 0).

    Raises:
        ValueError: For a bad mode, scale or floor (naming the field), or a controller whose
            submissions do not all fuse by eq. (1) / eq. (3).

    """

    def __init__(
        self,
        controller: Any,
        mode: str | FusionMode = FusionMode.RESIDUAL,
        logit_scale: float = DEFAULT_LOGIT_SCALE,
        floor: float = DEFAULT_FLOOR,
    ) -> None:
        self.mode = parse_fusion_mode(mode)
        for name, val in (("logit_scale", logit_scale), ("floor", floor)):
            if not (isinstance(val, int | float) and np.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {val!r}")
        self.logit_scale = float(logit_scale)
        self.floor = float(floor)
        self.controller = controller
        system = controller.system
        _check_table_kinds(system)
        self.features = FusionFeatures(controller)
        self.n_variables = len(self.features.variables)
        self.n_behaviours = len(self.features.behaviours)
        self.default = np.array(
            [system.variable_defaults[v] for v in system.variable_names], dtype=np.float64
        )
        index = dict(system.variable_index)
        missing = [v for v in ("v", "w", "grip") if v not in index]
        if missing:
            raise ValueError(
                f"learned fusion drives the actuation of variables v, w, grip; the controller's "
                f"behaviours have {list(system.variable_names)} (missing {missing})"
            )
        self._vars = (index["v"], index["w"], index["grip"])

    @property
    def action_shape(self) -> tuple[int, int]:
        """``(V, B)``: one action entry per variable and behaviour (variable-major)."""
        return (self.n_variables, self.n_behaviours)

    def inputs(self) -> FusionInputs:
        """Return the fusion inputs of the controller's last ``decide``."""
        return FusionInputs.of(self.controller.system)

    def observe(self, inputs: FusionInputs) -> NDArray[np.float32]:
        """``(E, R, D)`` observations (:class:`FusionFeatures`)."""
        return self.features(inputs)

    def logits(self, action: ArrayLike, inputs: FusionInputs) -> NDArray[np.float64]:
        """Logits ``(E, R, V, B)`` of normalised actions (clipped to ``[-1, 1]``)."""
        e, r = inputs.mask.shape[:2]
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0).reshape(
            e, r, self.n_variables, self.n_behaviours
        )
        z = self.logit_scale * a
        if self.mode is FusionMode.RESIDUAL:
            z = z + np.log(inputs.handcrafted + self.floor)
        return z

    def fused_actions(
        self, logits: ArrayLike, inputs: FusionInputs
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.float64]]:
        """Return the env actions ``(E, R, 3)``, the weights and the fused variables.

        Weights by :func:`masked_softmax` over :attr:`FusionInputs.mask`, fused by
        :func:`fuse`, actuated by the controller's actuation module.
        """
        w = masked_softmax(logits, inputs.mask)
        u = fuse(w, inputs.contributions, self.default)
        iv, iw, ig = self._vars
        act = self.controller.actuation(u[..., iv], u[..., iw], u[..., ig])
        return act, w, u

    def actions(self, action: ArrayLike, inputs: FusionInputs) -> NDArray[np.float32]:
        """Env actions ``(E, R, 3)`` for the policy's normalised actions ``(E, R, V * B)``."""
        return self.fused_actions(self.logits(action, inputs), inputs)[0]

    def handcrafted_logits(self, inputs: FusionInputs) -> NDArray[np.float64]:
        """``log`` of eq. (3)'s weights (``-inf`` where 0): the control's logits."""
        with np.errstate(divide="ignore"):
            out: NDArray[np.float64] = np.log(inputs.handcrafted)
        return out

    def residual_reference(self, n: int) -> NDArray[np.float32]:
        """``(n, V * B)`` the residual-mode action that starts from eq. (3)'s weights (zeros)."""
        return np.zeros((n, self.n_variables * self.n_behaviours), dtype=np.float32)

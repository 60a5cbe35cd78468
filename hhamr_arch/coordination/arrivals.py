"""Online estimate of the freight arrival phase (paper 5.1): an HMM forward filter.

The paper's plan has three states named after how much freight is received (5.1: reception =
"a big amount of freight is receipt", standard movement = "some freight is receipt", dispatch =
"no freight is receipt"). The robots do not see the warehouse's arrival phase; they see what
the dock broadcasts, its queue level, whose increments are the arrivals. This module turns those
increments into a belief over the phases the plan can read.

**Model.** The freight arrives as a Markov-modulated Poisson process: a hidden phase ``z_t`` in
(``heavy``, ``normal``, ``none``) follows a Markov chain with one-tick transition matrix ``T``,
and during a tick of length ``dt`` dock ``d`` receives ``Poisson(rate[z, d] * dt)`` items.
:class:`ArrivalModel` holds ``rate``, ``T``, ``dt`` and the initial phase law.

**Filter.** :class:`ArrivalPhaseFilter` keeps, per env, the *predictive* belief
``b_t = P(z_t | k_0 .. k_{t-1})`` (the phase of the coming tick given the arrivals seen so far)
and updates it once per tick, batch-first over envs::

    post      = b * prod_d Poisson(k_d ; rate[:, d] * dt)   (observed docks only), normalised
    b_next    = post @ T

Our choices, each for a reason:

* **Censoring.** A dock whose queue was full at the previous tick turns arrivals away and its
  level cannot rise, so its tick carries no information: it is left out of the likelihood
  instead of being read as "no arrival" (which would pull the belief towards ``none`` exactly
  when freight arrives fastest).
* **Increments.** The increment of a queue is its arrivals minus the items picked up in the
  tick; ``max(increment, 0)`` is used. A pick and an arrival in the same 0.1 s tick hide one
  arrival (in factory-4 under 1 % of arrivals: about 0.005 arrivals per tick at the heaviest).
* **Impossible observations.** An observation with zero likelihood under every phase (an
  arrival although every phase's rate is 0 — a model that does not fit) leaves the belief at its
  prediction rather than dividing by zero.

Where the parameters come from is the caller's choice; the baseline reads them from the
scenario (the warehouse's known arrival statistics), see
:func:`policies.baseline.arrivals.arrival_model`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import gammaln

from hhamr_arch.util.arrays import BoolArray, FloatArray

__all__ = ["PHASE_NAMES", "ArrivalModel", "ArrivalPhaseFilter", "phase_inputs"]

#: The arrival phases, in index order (the env's ``Phase`` order).
PHASE_NAMES: tuple[str, str, str] = ("heavy", "normal", "none")


@dataclass(frozen=True)
class ArrivalModel:
    """Parameters of the Markov-modulated arrival process.

    Attributes:
        rates: ``(P, D)`` arrivals per second at each dock in each phase (>= 0).
        transition: ``(P, P)`` one-tick phase transition matrix (rows sum to 1).
        initial: ``(P,)`` phase law at the start of an episode.
        dt: Tick length (s).

    Raises:
        ValueError: If a shape, a rate, a row of ``transition`` or ``initial`` is invalid.

    """

    rates: FloatArray
    transition: FloatArray
    initial: FloatArray
    dt: float

    def __post_init__(self) -> None:
        r = np.asarray(self.rates, dtype=np.float64)
        t = np.asarray(self.transition, dtype=np.float64)
        p0 = np.asarray(self.initial, dtype=np.float64)
        p = r.shape[0] if r.ndim == 2 else -1
        if r.ndim != 2 or not np.isfinite(r).all() or (r < 0).any():
            raise ValueError(
                f"ArrivalModel: rates must be a finite (phases, docks) array >= 0, got {r!r}"
            )
        if t.shape != (p, p) or (t < 0).any() or not np.allclose(t.sum(axis=1), 1.0):
            raise ValueError(
                f"ArrivalModel: transition must be a ({p}, {p}) stochastic matrix, got {t!r}"
            )
        if p0.shape != (p,) or (p0 < 0).any() or not np.isclose(p0.sum(), 1.0):
            raise ValueError(f"ArrivalModel: initial must be a law over {p} phases, got {p0!r}")
        if not self.dt > 0:
            raise ValueError(f"ArrivalModel: dt must be > 0, got {self.dt!r}")
        object.__setattr__(self, "rates", r)
        object.__setattr__(self, "transition", t)
        object.__setattr__(self, "initial", p0)

    @property
    def n_phases(self) -> int:
        """Number of phases ``P``."""
        return int(self.rates.shape[0])

    @property
    def n_docks(self) -> int:
        """Number of docks ``D``."""
        return int(self.rates.shape[1])


class ArrivalPhaseFilter:
    """Batch-first forward filter of the arrival phase (see the module docstring).

    Args:
        model: The arrival process.
        n_envs: Number of envs ``E``.
        capacity: ``(D,)`` queue capacity of each dock (for the censoring of full docks), or
            None (never censored; used when the counts are the true arrivals).

    """

    def __init__(
        self, model: ArrivalModel, n_envs: int, capacity: FloatArray | None = None
    ) -> None:
        self.model = model
        self.n_envs = int(n_envs)
        self.capacity = None if capacity is None else np.asarray(capacity, dtype=np.float64)
        self._lam = model.rates * model.dt  # (P, D)
        with np.errstate(divide="ignore"):
            self._log_lam = np.log(self._lam)
        self.belief = np.empty((self.n_envs, model.n_phases))
        self._queue = np.full((self.n_envs, model.n_docks), np.nan)
        self.reset()

    def reset(self, envs: BoolArray | None = None) -> None:
        """Start some (default all) envs again from the initial law, with no queue seen yet."""
        mask = slice(None) if envs is None else np.asarray(envs, dtype=np.bool_)
        self.belief[mask] = self.model.initial
        self._queue[mask] = np.nan

    def update(self, counts: FloatArray, observed: BoolArray | None = None) -> FloatArray:
        """One tick: weigh the belief by the arrivals seen, then predict the next tick's phase.

        Args:
            counts: ``(E, D)`` arrivals seen at each dock in the tick.
            observed: ``(E, D)`` docks whose count is informative (None: all).

        Returns:
            The predictive belief ``(E, P)`` (a view of :attr:`belief`).

        """
        k = np.asarray(counts, dtype=np.float64)
        obs = np.ones(k.shape, dtype=np.bool_) if observed is None else np.asarray(observed)
        # log Poisson(k; lam) per (env, phase, dock); lam = 0 gives 0 for k = 0 and -inf else
        with np.errstate(invalid="ignore"):
            term = (
                k[:, None, :] * self._log_lam[None] - self._lam[None] - gammaln(k + 1.0)[:, None, :]
            )
        term = np.where(k[:, None, :] == 0, -self._lam[None] + 0.0, term)
        loglik = np.where(obs[:, None, :], term, 0.0).sum(axis=2)  # (E, P)
        top = loglik.max(axis=1, keepdims=True)
        possible = np.isfinite(top[:, 0])
        like = np.exp(loglik - np.where(possible[:, None], top, 0.0))
        post = self.belief * np.where(possible[:, None], like, 1.0)
        total = post.sum(axis=1, keepdims=True)
        post = np.where(total > 0, post / np.where(total > 0, total, 1.0), self.belief)
        self.belief[:] = post @ self.model.transition
        return self.belief

    def observe_queue(self, queue: FloatArray) -> FloatArray:
        """One tick from the queue levels the docks broadcast (arrivals = positive increments).

        Args:
            queue: ``(E, D)`` items waiting at each dock now.

        Returns:
            The predictive belief ``(E, P)``; envs with no previous level (first tick after a
            reset) only keep their belief.

        """
        q = np.asarray(queue, dtype=np.float64)
        prev = self._queue.copy()
        seen = np.isfinite(prev)
        if self.capacity is not None:
            seen &= prev < self.capacity - 0.5  # a full dock hides its arrivals
        inc = np.maximum(np.nan_to_num(q - prev, nan=0.0), 0.0)
        self._queue[:] = q
        fresh = ~np.isfinite(prev).any(axis=1)
        if fresh.all():
            return self.belief
        keep = self.belief[fresh].copy()
        self.update(np.rint(inc), seen)
        self.belief[fresh] = keep
        return self.belief


def phase_inputs(belief: FloatArray) -> dict[str, FloatArray]:
    """Return the plan inputs of a belief: ``p_heavy``, ``p_normal``, ``p_none`` (each ``(E,)``)."""
    return {f"p_{name}": np.ascontiguousarray(belief[:, i]) for i, name in enumerate(PHASE_NAMES)}

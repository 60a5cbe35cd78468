"""The Communication module (paper section 2.2): robot-to-robot broadcast of state messages.

Every robot broadcasts, once per tick, a fixed message describing itself: its pose estimate and
the uncertainty of that estimate, its battery level, the mission it executes, the active state of
that mission, its load, whether it is alive, and the simulation time the message was composed at.
A batch of messages is one float array of shape ``(n_envs, n_robots, N_MESSAGE_FIELDS)``; the
trailing axis is indexed by :class:`MessageField`.

A :class:`CommunicationChannel` carries the messages to the other robots of the same env with

* a **range limit** (metres): a link exists only when sender and receiver are at most
  ``range_m`` apart at the tick the message is sent;
* a **loss probability**: every sender-receiver link of every tick is dropped independently with
  probability ``loss_probability`` (one uniform draw per link per tick from the channel's
  :class:`numpy.random.Generator`, drawn for every link whether or not it exists, so the random
  stream never depends on the robots' positions);
* a **latency** of ``latency_ticks`` whole ticks: a message sent at tick ``t`` reaches its
  receivers at tick ``t + latency_ticks`` (a ring buffer of ``latency_ticks + 1`` ticks). With
  ``latency_ticks == 0`` a message is received in the tick it was sent.

Each robot keeps an **inbox**: the latest copy it received of every other robot's message and the
tick that copy was sent at, hence its age. A robot always knows its own current message (the
diagonal of the inbox is refreshed every tick with age 0). A robot whose ``ALIVE`` field is 0 or
whose ``BATTERY`` is 0 or below sends nothing: the others keep its last message, which ages, and
the coordination layer treats it as silent once it is older than its timeout. Receivers always
listen (receiving costs nothing in this model).

A message may carry a **payload** beside its fixed fields (``step(messages, payload=...)``, an
array ``(n_envs, n_robots, P)``, e.g. the claim tables of the consensus-based assigner,
:mod:`~hhamr_arch.coordination.consensus`): it travels in the same packet, so over the same
links, with the same loss draws and the same latency, and every robot's inbox keeps the latest
payload received from every other robot (:attr:`Inbox.payload`). Without a payload the channel
does exactly what it did before (no extra draws, no extra buffers).

Everything is vectorised over ``(n_envs, n_senders, n_receivers)``; the inbox costs
``n_envs * n_robots**2 * N_MESSAGE_FIELDS`` floats (plus ``P`` per pair with a payload).

**Sparse links for large teams** (our choice): with a finite range and at least
:data:`SPARSE_MIN_ROBOTS` robots per env, the channel finds the links in range with a k-d tree
(:class:`scipy.spatial.cKDTree`, one tree over all envs, the envs set apart along x), keeps the
links of a tick as a sorted array of flat ``(env, receiver, sender)`` indices, draws the loss
only for those links (in that order) and delivers only over them. It delivers exactly the links
the dense path delivers for the same positions and the same loss outcomes; the loss draws differ
(one per link in range instead of one per pair), so the random stream then depends on the
positions, with the same loss rate. Smaller teams (every shipped scenario) keep the dense path
and its draws bit for bit. The inbox stays dense ``(n_envs, n_robots, n_robots, F)``: the
coordinator's replicated views read it so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt
from pydantic import Field
from scipy.spatial import cKDTree

from hhamr_arch.coordination.errors import CoordinationConfigError
from hhamr_arch.util.arrays import BoolArray, FloatArray, IntArray
from hhamr_arch.util.models import StrictModel

__all__ = [
    "NEVER_RECEIVED",
    "N_MESSAGE_FIELDS",
    "SPARSE_MIN_ROBOTS",
    "CommunicationChannel",
    "CommunicationConfig",
    "Inbox",
    "MessageField",
    "make_messages",
]


#: Value of :attr:`Inbox.sent_tick` for a link over which nothing was ever received.
NEVER_RECEIVED: int = -1

#: Robots per env from which a channel with a finite range finds, draws and delivers only the
#: links in range (see the module docstring). Our choice: above every shipped scenario (hall-32
#: has 32 robots, hall-gen-64 64), so those keep the dense path and its random stream; at 256
#: robots in hall-gen-256 (113 x 85 m, range 40 m) a minority of the pairs are in range.
SPARSE_MIN_ROBOTS: int = 128


class MessageField(IntEnum):
    """Index of each field along the trailing axis of a message array.

    Attributes:
        X: Estimated x position of the robot in the world frame (m).
        Y: Estimated y position of the robot in the world frame (m).
        THETA: Estimated heading (rad).
        POS_STD: Uncertainty of the position estimate: the root mean square of the x and y
            standard deviations (m).
        HEADING_STD: Standard deviation of the heading estimate (rad).
        BATTERY: Battery level as a fraction of full charge, in [0, 1].
        MISSION: Index of the mission the robot executes in the coordinator's mission catalogue,
            or -1 when it has none.
        STATE: Index of the active state of that mission (controller-defined), or -1.
        LOAD: Load carried, in freight units (0 when empty).
        ALIVE: 1 while the robot is operating, 0 once it has stopped (dead or battery out).
        TIMESTAMP: Simulation time at which the message was composed (s).

    """

    X = 0
    Y = 1
    THETA = 2
    POS_STD = 3
    HEADING_STD = 4
    BATTERY = 5
    MISSION = 6
    STATE = 7
    LOAD = 8
    ALIVE = 9
    TIMESTAMP = 10


#: Length of the trailing axis of a message array.
N_MESSAGE_FIELDS: int = len(MessageField)


def make_messages(
    *,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    theta: npt.ArrayLike = 0.0,
    pos_std: npt.ArrayLike = 0.0,
    heading_std: npt.ArrayLike = 0.0,
    battery: npt.ArrayLike = 1.0,
    mission: npt.ArrayLike = -1,
    state: npt.ArrayLike = -1,
    load: npt.ArrayLike = 0.0,
    alive: npt.ArrayLike = True,
    timestamp: npt.ArrayLike = 0.0,
) -> FloatArray:
    """Pack per-robot quantities into a message array.

    Every argument broadcasts against ``x``, whose shape ``(n_envs, n_robots)`` fixes the batch.

    Args:
        x: Estimated x position (m), shape ``(n_envs, n_robots)``.
        y: Estimated y position (m).
        theta: Estimated heading (rad).
        pos_std: Position uncertainty (m), see :attr:`MessageField.POS_STD`.
        heading_std: Heading uncertainty (rad).
        battery: Battery level in [0, 1].
        mission: Assigned mission index (-1 for none).
        state: Active mission state index (-1 for none).
        load: Load carried (freight units).
        alive: Whether the robot is operating.
        timestamp: Simulation time the message is composed at (s).

    Returns:
        A float64 array of shape ``(n_envs, n_robots, N_MESSAGE_FIELDS)``.

    Raises:
        ValueError: If ``x`` is not two-dimensional or an argument does not broadcast to it.

    """
    xa = np.asarray(x, dtype=np.float64)
    if xa.ndim != 2:
        raise ValueError(
            f"make_messages: x must have shape (n_envs, n_robots), got shape {xa.shape}; "
            "pass a 2-D array (a single env is a batch of one: x[None, :])."
        )
    out = np.empty((*xa.shape, N_MESSAGE_FIELDS), dtype=np.float64)
    values = (
        (MessageField.X, xa),
        (MessageField.Y, y),
        (MessageField.THETA, theta),
        (MessageField.POS_STD, pos_std),
        (MessageField.HEADING_STD, heading_std),
        (MessageField.BATTERY, battery),
        (MessageField.MISSION, mission),
        (MessageField.STATE, state),
        (MessageField.LOAD, load),
        (MessageField.ALIVE, alive),
        (MessageField.TIMESTAMP, timestamp),
    )
    for field, value in values:
        try:
            out[..., field] = value
        except (ValueError, TypeError) as exc:
            raise ValueError(
                f"make_messages: {field.name.lower()} has shape {np.shape(value)}, which does "
                f"not broadcast to the batch shape {xa.shape} of x."
            ) from exc
    return out


@dataclass(frozen=True)
class Inbox:
    """What every robot has received: its latest copy of every robot's message.

    The arrays are read-only views of the channel's buffers: the channel's next
    :meth:`CommunicationChannel.step` or :meth:`CommunicationChannel.reset` updates them in
    place (no copy is made per tick); call :meth:`copy` to keep a snapshot.

    Attributes:
        messages: Latest received messages, shape ``(n_envs, n_receivers, n_senders, F)``:
            ``messages[e, i, j]`` is robot ``i``'s copy of robot ``j``'s message. Entries never
            received are NaN. The diagonal is each robot's own current message.
        known: Whether anything was ever received over the link, ``(n_envs, n_receivers,
            n_senders)``; the diagonal is always True.
        sent_tick: The tick at which the held copy was sent, or :data:`NEVER_RECEIVED`.
        tick: The current tick (the channel's step count minus one).
        payload: Latest received payloads ``(n_envs, n_receivers, n_senders, P)`` (NaN never
            received; the diagonal is each robot's own current payload), or None when no
            payload was ever sent since the last reset.

    """

    messages: FloatArray
    known: BoolArray
    sent_tick: IntArray
    tick: int
    payload: FloatArray | None = None

    @property
    def age_ticks(self) -> IntArray:
        """Age of each held copy in ticks; -1 where nothing was ever received."""
        return np.where(self.known, self.tick - self.sent_tick, NEVER_RECEIVED)

    def copy(self) -> Inbox:
        """Return an inbox whose arrays are independent copies (safe to keep across steps)."""
        return Inbox(
            messages=self.messages.copy(),
            known=self.known.copy(),
            sent_tick=self.sent_tick.copy(),
            tick=self.tick,
            payload=None if self.payload is None else self.payload.copy(),
        )


class CommunicationConfig(StrictModel):
    """Channel parameters as declared in a coordination YAML file (``communication:``).

    Attributes:
        range_m: Maximum link distance (m); omit or null for no limit.
        loss_probability: I.i.d. per-link, per-tick drop probability in [0, 1].
        latency_ticks: Whole ticks between sending and receiving (>= 0).

    """

    range_m: float | None = Field(default=None, gt=0.0)
    loss_probability: float = Field(default=0.0, ge=0.0, le=1.0)
    latency_ticks: int = Field(default=0, ge=0, le=10_000)


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class CommunicationChannel:
    """Broadcast channel with range limit, i.i.d. link loss and fixed latency, batched over envs.

    Args:
        n_envs: Number of independent envs (links never cross envs).
        n_robots: Number of robots per env.
        range_m: Maximum sender-receiver distance (m) for a link, evaluated at send time;
            ``math.inf`` (default) for no limit.
        loss_probability: Probability in [0, 1] that a link drops a message, independently per
            sender-receiver pair and per tick.
        latency_ticks: Whole ticks between sending and receiving (>= 0).
        rng: Generator used for the loss draws; :meth:`reset` replaces it. When omitted, a
            generator must be given to :meth:`reset` before the first step.
        sparse: Use the sparse links (module docstring): None (default) from
            :data:`SPARSE_MIN_ROBOTS` robots on with a finite range; True or False forces it
            (True needs a finite range).

    Raises:
        CoordinationConfigError: If an argument is out of range (the message says which and the
            allowed values).

    """

    def __init__(
        self,
        n_envs: int,
        n_robots: int,
        *,
        range_m: float = math.inf,
        loss_probability: float = 0.0,
        latency_ticks: int = 0,
        rng: np.random.Generator | None = None,
        sparse: bool | None = None,
    ) -> None:
        if int(n_envs) < 1 or int(n_robots) < 1:
            raise CoordinationConfigError(
                f"CommunicationChannel: n_envs and n_robots must be >= 1, got n_envs={n_envs}, "
                f"n_robots={n_robots}."
            )
        if not (range_m > 0.0):
            raise CoordinationConfigError(
                f"CommunicationChannel: range_m must be > 0 (metres; math.inf for no limit), "
                f"got {range_m!r}."
            )
        if not (0.0 <= loss_probability <= 1.0):
            raise CoordinationConfigError(
                "CommunicationChannel: loss_probability must lie in [0, 1], got "
                f"{loss_probability!r}."
            )
        if int(latency_ticks) != latency_ticks or latency_ticks < 0:
            raise CoordinationConfigError(
                "CommunicationChannel: latency_ticks must be a whole number of ticks >= 0, got "
                f"{latency_ticks!r}."
            )
        if sparse and not math.isfinite(range_m):
            raise CoordinationConfigError(
                "CommunicationChannel: sparse=True needs a finite range_m (metres), got "
                f"{range_m!r}; with no range limit every pair is a link."
            )
        self.n_envs = int(n_envs)
        self.n_robots = int(n_robots)
        self.range_m = float(range_m)
        #: Whether the links are found, drawn and delivered sparsely (module docstring).
        self.sparse = (
            bool(sparse)
            if sparse is not None
            else math.isfinite(range_m) and self.n_robots >= SPARSE_MIN_ROBOTS
        )
        self.loss_probability = float(loss_probability)
        self.latency_ticks = int(latency_ticks)
        e, r, f = self.n_envs, self.n_robots, N_MESSAGE_FIELDS
        depth = self.latency_ticks + 1
        self._buf_messages = np.zeros((depth, e, r, f), dtype=np.float64)
        # Links are stored receiver-major, (depth, E, receiver, sender), ready for delivery.
        self._buf_links = np.zeros((depth, e, r, r), dtype=np.bool_)
        self._inbox = np.full((e, r, r, f), np.nan, dtype=np.float64)
        self._sent_tick = np.full((e, r, r), NEVER_RECEIVED, dtype=np.int64)
        self._delivered = np.zeros((e, r, r), dtype=np.bool_)
        self._known = np.zeros((e, r, r), dtype=np.bool_)
        # Read-only views handed out in every Inbox (the buffers are updated in place).
        self._ro_inbox = _readonly(self._inbox)
        self._ro_known = _readonly(self._known)
        self._ro_sent_tick = _readonly(self._sent_tick)
        self._ro_delivered = _readonly(self._delivered)
        self._not_self = ~np.eye(r, dtype=np.bool_)
        self._diag = np.arange(r)
        self._tick = -1
        self._rng = rng
        # Payload buffers, allocated at the first step that carries one (see the module doc).
        self._buf_payload: FloatArray | None = None
        self._inbox_payload: FloatArray | None = None
        # Sparse path: the links of each ring slot as sorted flat (env, receiver, sender)
        # indices into an (E, R, R) array.
        self._sparse_links: list[IntArray] = [
            np.zeros(0, dtype=np.int64) for _ in range(self.latency_ticks + 1)
        ]

    @classmethod
    def from_config(
        cls,
        config: CommunicationConfig,
        n_envs: int,
        n_robots: int,
        rng: np.random.Generator | None = None,
    ) -> CommunicationChannel:
        """Build a channel from its YAML section.

        Args:
            config: The validated ``communication`` section.
            n_envs: Number of envs.
            n_robots: Robots per env.
            rng: Optional generator (else give one to :meth:`reset`).

        Returns:
            The channel.

        """
        return cls(
            n_envs,
            n_robots,
            range_m=math.inf if config.range_m is None else config.range_m,
            loss_probability=config.loss_probability,
            latency_ticks=config.latency_ticks,
            rng=rng,
        )

    @property
    def tick(self) -> int:
        """Index of the last step taken (-1 before the first step)."""
        return self._tick

    @property
    def delivered(self) -> BoolArray:
        """Links delivered in the last step, ``(n_envs, n_receivers, n_senders)``, read-only."""
        return self._ro_delivered

    def reset(self, rng: np.random.Generator) -> None:
        """Empty the buffers and inboxes and take a new generator.

        Args:
            rng: The generator for the loss draws, derived by the caller from the episode seed.

        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(
                f"CommunicationChannel.reset: rng must be a numpy.random.Generator, got "
                f"{type(rng).__name__}; derive one from the episode seed."
            )
        self._rng = rng
        self._buf_messages.fill(0.0)
        self._buf_links.fill(False)
        self._inbox.fill(np.nan)
        self._sent_tick.fill(NEVER_RECEIVED)
        self._known.fill(False)
        self._delivered.fill(False)
        self._buf_payload = self._inbox_payload = None
        for k in range(len(self._sparse_links)):
            self._sparse_links[k] = np.zeros(0, dtype=np.int64)
        self._tick = -1

    def reset_envs(self, envs: BoolArray) -> None:
        """Empty the inboxes and in-flight messages of some envs (e.g. on auto-reset).

        The generator and the tick counter are kept.

        Args:
            envs: Boolean mask ``(n_envs,)`` of the envs to clear.

        """
        envs = np.asarray(envs, dtype=np.bool_)
        if envs.shape != (self.n_envs,):
            raise ValueError(
                f"CommunicationChannel.reset_envs: envs must be a boolean mask of shape "
                f"({self.n_envs},), got {envs.shape}"
            )
        self._buf_links[:, envs] = False
        rr = self.n_robots * self.n_robots
        for k, idx in enumerate(self._sparse_links):
            self._sparse_links[k] = idx[~envs[idx // rr]]
        self._inbox[envs] = np.nan
        self._sent_tick[envs] = NEVER_RECEIVED
        self._known[envs] = False
        self._delivered[envs] = False
        if self._inbox_payload is not None:
            self._inbox_payload[envs] = np.nan

    def step(
        self,
        messages: FloatArray,
        positions: FloatArray | None = None,
        payload: FloatArray | None = None,
    ) -> Inbox:
        """Send this tick's messages, deliver those whose latency has elapsed, return the inbox.

        Args:
            messages: Every robot's message, ``(n_envs, n_robots, N_MESSAGE_FIELDS)``.
            payload: Optional extra floats every robot sends in the same packet,
                ``(n_envs, n_robots, P)`` with the same ``P`` at every step until the next
                :meth:`reset` (see the module docstring); None sends none.
            positions: Positions ``(n_envs, n_robots, 2)`` (m) used for the range limit. The
                physical range depends on where the robots really are, so a simulator passes the
                true positions here; when omitted, the positions in the messages (the robots'
                estimates) are used, which is what a real robot without ground truth has.

        Returns:
            The inbox after delivery (read-only views, see :class:`Inbox`).

        Raises:
            ValueError: If an array has the wrong shape.
            RuntimeError: If no generator was given and the loss probability is positive.

        """
        e, r, f = self.n_envs, self.n_robots, N_MESSAGE_FIELDS
        if messages.shape != (e, r, f):
            raise ValueError(
                f"CommunicationChannel.step: messages must have shape (n_envs, n_robots, "
                f"N_MESSAGE_FIELDS) = {(e, r, f)}, got {messages.shape}; build them with "
                "make_messages()."
            )
        self._tick += 1
        tick = self._tick
        depth = self.latency_ticks + 1
        slot = tick % depth

        # Which senders transmit this tick.
        sending = (messages[..., MessageField.ALIVE] > 0.5) & (
            messages[..., MessageField.BATTERY] > 0.0
        )
        if self.sparse:
            return self._step_sparse(messages, positions, payload, sending, tick, slot)
        links = self._buf_links[slot]  # (E, receiver, sender)
        np.logical_and(sending[:, None, :], self._not_self, out=links)
        if math.isfinite(self.range_m):
            if positions is None:
                pos = messages[..., MessageField.X : MessageField.Y + 1]
            else:
                if positions.shape != (e, r, 2):
                    raise ValueError(
                        "CommunicationChannel.step: positions must have shape (n_envs, n_robots, "
                        f"2) = {(e, r, 2)}, got {positions.shape}."
                    )
                pos = positions
            dx = pos[:, :, None, 0] - pos[:, None, :, 0]
            dy = pos[:, :, None, 1] - pos[:, None, :, 1]
            links &= dx * dx + dy * dy <= self.range_m * self.range_m
        if self.loss_probability > 0.0:
            if self._rng is None:
                raise RuntimeError(
                    "CommunicationChannel.step: no random generator; call reset(rng) with a "
                    "generator derived from the episode seed first."
                )
            links &= self._rng.random((e, r, r)) >= self.loss_probability
        self._buf_messages[slot] = messages
        if payload is not None:
            self._stage_payload(payload, slot)

        # Deliver the messages sent latency_ticks ago (the slot written this tick when latency 0).
        sent = tick - self.latency_ticks
        if sent >= 0:
            rslot = sent % depth
            deliver = self._buf_links[rslot]
            np.copyto(
                self._inbox,
                self._buf_messages[rslot][:, None, :, :],
                where=deliver[..., None],
            )
            np.copyto(self._sent_tick, sent, where=deliver)
            self._known |= deliver
            self._delivered[...] = deliver
            if self._inbox_payload is not None and self._buf_payload is not None:
                np.copyto(
                    self._inbox_payload,
                    self._buf_payload[rslot][:, None, :, :],
                    where=deliver[..., None],
                )
        else:
            self._delivered.fill(False)

        # A robot always knows its own current message.
        return self._know_own(messages, tick, payload)

    def _positions(self, messages: FloatArray, positions: FloatArray | None) -> FloatArray:
        """Return the positions the range limit uses (see :meth:`step`), shape-checked."""
        if positions is None:
            return messages[..., MessageField.X : MessageField.Y + 1]
        e, r = self.n_envs, self.n_robots
        if positions.shape != (e, r, 2):
            raise ValueError(
                "CommunicationChannel.step: positions must have shape (n_envs, n_robots, "
                f"2) = {(e, r, 2)}, got {positions.shape}."
            )
        return positions

    def links_in_range(self, positions: FloatArray, sending: BoolArray) -> IntArray:
        """Return the links in range this tick as sorted flat ``(env, receiver, sender)`` indices.

        One k-d tree over all envs (each env shifted along x by more than the range past the
        previous one, so no pair crosses envs); a link joins two distinct robots at most
        ``range_m`` apart whose sender transmits; a robot at a non-finite position has none.

        Args:
            positions: ``(n_envs, n_robots, 2)`` (m).
            sending: ``(n_envs, n_robots)`` whether each robot transmits.

        Returns:
            Sorted int64 indices into an ``(n_envs, n_robots, n_robots)`` array.

        """
        e, r = self.n_envs, self.n_robots
        pts = np.array(positions, dtype=np.float64).reshape(e * r, 2)
        # a robot at a NaN or infinite position is in nobody's range (as on the dense path)
        finite = np.flatnonzero(np.isfinite(pts).all(axis=1))
        if e > 1 and finite.size:
            xs = pts[finite, 0]
            span = float(xs.max() - xs.min()) + 2.0 * self.range_m + 1.0
            pts[:, 0] += np.repeat(np.arange(e, dtype=np.float64) * span, r)
        pairs = cKDTree(pts[finite]).query_pairs(self.range_m, output_type="ndarray")
        a, b = finite[pairs[:, 0]], finite[pairs[:, 1]]
        recv = np.concatenate([a, b])
        send = np.concatenate([b, a])
        send_ok = sending.reshape(e * r)[send]
        recv, send = recv[send_ok], send[send_ok]
        env = recv // r
        flat = (recv * r) + (send - env * r)
        flat.sort()
        return flat

    def _step_sparse(
        self,
        messages: FloatArray,
        positions: FloatArray | None,
        payload: FloatArray | None,
        sending: BoolArray,
        tick: int,
        slot: int,
    ) -> Inbox:
        """:meth:`step` over the links in range only (module docstring)."""
        e, r, f = self.n_envs, self.n_robots, N_MESSAGE_FIELDS
        depth = self.latency_ticks + 1
        links = self.links_in_range(self._positions(messages, positions), sending)
        if self.loss_probability > 0.0:
            if self._rng is None:
                raise RuntimeError(
                    "CommunicationChannel.step: no random generator; call reset(rng) with a "
                    "generator derived from the episode seed first."
                )
            links = links[self._rng.random(links.shape[0]) >= self.loss_probability]
        self._sparse_links[slot] = links
        self._buf_messages[slot] = messages
        if payload is not None:
            self._stage_payload(payload, slot)

        delivered = self._delivered.reshape(-1)
        delivered.fill(False)
        sent = tick - self.latency_ticks
        if sent >= 0:
            rslot = sent % depth
            idx = self._sparse_links[rslot]
            sender = (idx // (r * r)) * r + idx % r  # flat (env, sender) of each link
            self._inbox.reshape(e * r * r, f)[idx] = self._buf_messages[rslot].reshape(e * r, f)[
                sender
            ]
            self._sent_tick.reshape(-1)[idx] = sent
            self._known.reshape(-1)[idx] = True
            delivered[idx] = True
            if self._inbox_payload is not None and self._buf_payload is not None:
                p = self._inbox_payload.shape[3]
                self._inbox_payload.reshape(e * r * r, p)[idx] = self._buf_payload[rslot].reshape(
                    e * r, p
                )[sender]

        return self._know_own(messages, tick, payload)

    def _know_own(self, messages: FloatArray, tick: int, payload: FloatArray | None) -> Inbox:
        """Write each robot's own message to its diagonal (it always knows it); the inbox."""
        self._inbox[:, self._diag, self._diag] = messages
        self._sent_tick[:, self._diag, self._diag] = tick
        self._known[:, self._diag, self._diag] = True
        if payload is not None and self._inbox_payload is not None:
            self._inbox_payload[:, self._diag, self._diag] = payload
        return self.inbox()

    def _stage_payload(self, payload: FloatArray, slot: int) -> None:
        """Check a payload, allocate its buffers at the first one, store it in ring ``slot``."""
        e, r = self.n_envs, self.n_robots
        p = np.asarray(payload, dtype=np.float64)
        if p.ndim != 3 or p.shape[:2] != (e, r):
            raise ValueError(
                f"CommunicationChannel.step: payload must have shape (n_envs, n_robots, P) = "
                f"({e}, {r}, P), got {p.shape}."
            )
        if self._buf_payload is None:
            self._buf_payload = np.full((self.latency_ticks + 1, e, r, p.shape[2]), np.nan)
            self._inbox_payload = np.full((e, r, r, p.shape[2]), np.nan)
        elif self._buf_payload.shape[3] != p.shape[2]:
            raise ValueError(
                f"CommunicationChannel.step: payload width changed from "
                f"{self._buf_payload.shape[3]} to {p.shape[2]} floats; keep it fixed between "
                "resets."
            )
        self._buf_payload[slot] = p

    def inbox(self) -> Inbox:
        """Return the current inbox (read-only views)."""
        return Inbox(
            messages=self._ro_inbox,
            known=self._ro_known,
            sent_tick=self._ro_sent_tick,
            tick=self._tick,
            payload=None if self._inbox_payload is None else _readonly(self._inbox_payload),
        )

"""A bumper back-off: the basic behaviour that gets a robot out of a contact it keeps pressing.

Importing this module registers ``bumper_back_off``. It is not part of the shipped behaviours
(``configs/controllers/baseline/behaviours.yaml``); ``baseline/behaviours-contact.yaml`` adds it
to every navigation submission, and the controller preset
``configs/controllers/baseline-contact.yaml`` runs that file (docs/mujoco.md, "The baseline in
MuJoCo").

Why: under rigid-body physics (the MuJoCo core) a robot whose displacement behaviour drives it
into a wall or a teammate keeps pressing: its wheels creep and skid, which its encoders do not
see, and its pose estimate drifts until the localiser rejects every landmark. On the 2D core a
push-out separates the robots instead. The behaviour is of the paper's kind (section 3): a
motivation from a percept (the bumper), contributions to ``v`` and ``w``, fused with the other
behaviours of the submission by its composition table, and limited by the fatigue factor so that
it cannot keep a robot backing off for ever. *Our choice*: the paper's warehouse robots avoid
obstacles with their range sensors and name no bumper behaviour.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from hhamr_arch.behaviour import Behaviour, TickContext, register_behaviour
from hhamr_arch.util.arrays import FloatArray
from hhamr_arch.util.models import StrictModel

__all__ = ["BumperBackOff", "BumperBackOffParams"]

Percepts = Mapping[str, Any]


class BumperBackOffParams(StrictModel):
    """Parameters of ``bumper_back_off``.

    Attributes:
        contact: Name of the boolean contact percept (the bumper).
        side: Name of the percept that says on which side the contact is: a bearing in the
            robot frame (rad, positive to the left), e.g. the nearest obstacle's.
        speed: Speed (m/s, positive) at which the robot moves away from the contact: in
            reverse when the contact is ahead of its axle, forwards when it is behind.
        turn_speed: Turn rate (rad/s, positive) that swings the robot's end in contact away
            from the contact side.
        hold_time: Seconds the back-off goes on after the last tick in contact.
        clear_time: Seconds without contact after which the behaviour's goal (being clear)
            counts as accomplished; this restarts its fatigue clock, so only back-offs that
            follow each other within ``clear_time`` add up towards its fatigue.
        motivation: Motivation while backing off.

    """

    contact: str = "bumper"
    side: str = "obstacle_bearing"
    speed: float = Field(default=0.15, gt=0.0)
    turn_speed: float = Field(default=1.0, ge=0.0)
    hold_time: float = Field(default=1.0, gt=0.0)
    clear_time: float = Field(default=5.0, ge=0.0)
    motivation: float = Field(default=1.0, ge=0.0, le=1.0)


@register_behaviour("bumper_back_off")
class BumperBackOff(Behaviour):
    """Back off from a bumper contact and turn away from its side, for a short time.

    Motivation: ``motivation`` from a tick whose contact percept is true until ``hold_time``
    seconds after the last such tick, else 0. At every tick in contact the behaviour notes the
    side of the contact from the ``side`` bearing ``b``: ahead of the axle (``cos b >= 0``) it
    backs off in reverse, behind it forwards, and ``b >= 0`` is a contact on the left.
    Contributions while backing off: ``v = -speed`` (ahead) or ``+speed`` (behind), and a turn
    of ``turn_speed`` that swings the end in contact away from the contact, i.e.
    ``w = side * direction * turn_speed`` with ``side`` +1 left / -1 right and ``direction``
    -1 in reverse / +1 forwards (a contact ahead on the left: reverse and turn right).
    Accomplished (the fatigue clock's fall restarts) once no contact was seen for
    ``clear_time`` seconds.
    """

    variables = ("v", "w")
    Params = BumperBackOffParams

    def requirements(self) -> frozenset[str]:
        """Return the contact and side percepts."""
        return frozenset({self.params.contact, self.params.side})

    def setup(self, shape: tuple[int, int], rng: np.random.Generator) -> None:
        """Forget every contact: no back-off in progress, no side known."""
        self._until = np.full(shape, -np.inf)
        self._last = np.full(shape, -np.inf)
        self._side = np.ones(shape)
        self._direction = -np.ones(shape)

    def motivation(self, percepts: Percepts, ctx: TickContext) -> FloatArray:
        """Note the contacts of this tick; motivated while a back-off is in progress."""
        p = self.params
        contact = np.asarray(percepts[p.contact], dtype=bool)
        if contact.any():
            b = np.asarray(percepts[p.side], dtype=np.float64)
            self._side = np.where(contact, np.where(b >= 0.0, 1.0, -1.0), self._side)
            self._direction = np.where(
                contact, np.where(np.cos(b) >= 0.0, -1.0, 1.0), self._direction
            )
            self._last = np.where(contact, ctx.time, self._last)
            self._until = np.where(contact, ctx.time + p.hold_time, self._until)
        return p.motivation * (ctx.time < self._until)

    def contributions(self, percepts: Percepts, ctx: TickContext) -> dict[str, FloatArray]:
        """Move away from the contact and turn the end in contact away from its side."""
        p = self.params
        return {
            "v": p.speed * self._direction,
            "w": p.turn_speed * self._side * self._direction,
        }

    def accomplished(self, percepts: Percepts, ctx: TickContext) -> NDArray[np.bool_]:
        """Return true where no contact was seen for ``clear_time`` seconds."""
        return np.asarray(ctx.time - self._last >= self.params.clear_time)

"""Generated distribution halls for any team size: ``hall-gen-<N>`` and ``longhall-gen-<N>``.

Two families, both with hall-32's floor area, docks, boxes, chargers and dispatch areas per
robot: ``hall-gen-<N>`` grows in both directions (below), so its trips grow with the square
root of the team; ``longhall-gen-<N>`` (:func:`long_hall_document`) is 40 m deep and grows in
length only, so a trip from a dock to a box does not grow with the team (the halls of the
team-throughput study).

A hall for ``N`` robots keeps the floor area, docks, boxes, chargers and dispatch areas per robot
of the shipped ``hall-32`` (40 m x 30 m for 32 robots: 37.5 m² per robot), so that scaling
studies compare like with like instead of crowding more robots into one hall:

=================  ===========================================================================
hall               ``W x H`` with ``W = sqrt(37.5 N * 4/3)`` (aspect 4:3, at least 14 m x 10.5 m)
docks              ``max(1, N // 16)`` on the left wall (hall-32 has 2), capacity 16 each,
                   hall-32's arrival process per dock (rates are per dock)
boxes              ``4 * max(1, ceil(N / 32))`` on the right wall, types A-D in turn, pickable
dispatch areas     ``max(1, N // 32)`` on the top wall
chargers           ``max(1, N // 8)``, alternating between the bottom and the top wall
shelves            4 m x 0.8 m, in columns every 8 m from x = 12 m to 8 m before the right
                   wall and rows every 6 m, with a pillar between every other pair of columns
landmarks          about every 5 m along the walls and at the left end of every shelf
episode            ``3000 * W / 40`` steps of 0.1 s (hall-32's 5 minutes scaled with the
                   distance a delivery covers)
=================  ===========================================================================

Everything else (robot types cycling 3 KertrolBots : 1 YAIR, battery, sensors) is hall-32's.
*Our choice*, for ``hhamr bench scale`` and the scaling study of docs/benchmarks.md; the paper's
use case (section 5) is one small warehouse. Use one like any shipped scenario:
``load_scenario("hall-gen-256")``, ``hhamr run --scenario hall-gen-64``. The baseline for these
halls is ``configs/controllers/baseline-hall.yaml``, whose tactic slots grow with the team and
the docks and whose robots serve the nearest dock and box (``hhamr run --scenario
longhall-gen-64 --controller-arg config=configs/controllers/baseline-hall.yaml``); the shipped
``baseline.yaml`` keeps the factory's fixed slots (3 receivers + 1 charger) whatever the team.
"""

from __future__ import annotations

import math
import re
from typing import Any

__all__ = ["GENERATED_HALL", "generated_document", "hall_document", "long_hall_document"]

#: Scenario names that are generated, not shipped: ``hall-gen-<robots>`` and
#: ``longhall-gen-<robots>``.
GENERATED_HALL = re.compile(r"(hall|longhall)-gen-(\d{1,4})")
_AREA_PER_ROBOT = 40.0 * 30.0 / 32.0
_FREIGHT = ("A", "B", "C", "D")


def _along(length: float, n: int) -> list[float]:
    """``n`` positions spread evenly along a wall of ``length`` (centres of equal sections)."""
    return [length * (k + 0.5) / n for k in range(n)]


def hall_document(n_robots: int) -> dict[str, Any]:
    """Return the scenario document (the YAML's content) of the hall for ``n_robots`` robots.

    Args:
        n_robots: Team size (1 to 1024, the scenario's robot limit).

    Returns:
        A mapping that :func:`~hhamr_env.warehouse.scenario.load_scenario` validates.

    Raises:
        ValueError: If ``n_robots`` is out of range.

    """
    _check(n_robots)
    width = max(14.0, round(math.sqrt(_AREA_PER_ROBOT * n_robots * 4.0 / 3.0), 1))
    height = round(width * 0.75, 1)
    n_docks = max(1, n_robots // 16)
    n_boxes = 4 * max(1, math.ceil(n_robots / 32))
    n_dispatch = max(1, n_robots // 32)
    n_chargers = max(1, n_robots // 8)
    docks = [_dock(k, y) for k, y in enumerate(_along(height, n_docks))]
    box_side = min(1.6, round(0.8 * height / n_boxes, 2))  # 1024 robots: 128 boxes on one wall
    boxes = [_box(k, width, y, box_side) for k, y in enumerate(_along(height, n_boxes))]
    dispatch: list[dict[str, Any]] = [
        {
            "name": f"dispatch_{k}",
            "body": {"center": [x, height - 0.2], "size": [1.6, 0.4]},
            "drop_point": [x, height - 0.55],
            "facing_deg": 90.0,
        }
        for k, x in enumerate(_along(width, n_dispatch + 1)[:n_dispatch])
    ]
    bottom = _along(width, (n_chargers + 1) // 2)
    top = _along(width, n_chargers // 2) if n_chargers > 1 else []
    chargers = [
        {"name": f"charger_{k}", "center": [x, 0.6], "radius": 0.45} for k, x in enumerate(bottom)
    ] + [
        {"name": f"charger_{len(bottom) + k}", "center": [x, height - 0.6], "radius": 0.45}
        for k, x in enumerate(top)
    ]
    description = (
        f"Generated hall for {n_robots} robots: {width:g} m x {height:g} m, {n_docks} docks, "
        f"{n_boxes} boxes, {n_dispatch} dispatch areas, {n_chargers} chargers "
        "(hall-32's area, docks, boxes and chargers per robot)."
    )
    return _document(
        f"hall-gen-{n_robots}",
        description,
        n_robots,
        (width, height),
        docks,
        boxes,
        dispatch,
        chargers,
        max_cycles=round(3000 * width / 40.0),
    )


def long_hall_document(n_robots: int) -> dict[str, Any]:
    """Return the document of the long hall for ``n_robots`` robots (``longhall-gen-<N>``).

    The hall of :func:`hall_document` grows in both directions, so a trip from a dock on the
    left wall to a box on the right wall grows with the square root of the team (57 m across
    for 64 robots, 113 m for 256) and a robot's delivery rate falls with it. A long hall keeps
    hall-32's 37.5 m² and docks, boxes, chargers and dispatch areas per robot but grows only
    in length, as an I-shaped cross-dock building does: 40 m deep (hall-32's width) from 32
    robots on, ``37.5 N / 40`` m long, so a dock-to-box trip is about 40 m whatever the team.

    =================  =======================================================================
    hall               ``N <= 32``: as :func:`hall_document`; larger: ``40 x 37.5 N / 40`` m
                       (64 robots: 40 m x 60 m; 256: 40 m x 240 m)
    docks, dispatch    ``max(1, N // 16)`` docks and ``max(1, N // 32)`` dispatch areas on the
                       left wall, evenly along it, a dispatch area after every second dock
    boxes, chargers    ``4 * max(1, ceil(N / 32))`` boxes (types A-D in turn, so every type has
                       a box within four box spacings of every point of the wall) and
                       ``max(1, N // 8)`` chargers on the right wall, evenly along it, a charger
                       after every box while there are chargers
    shelves, landmarks as :func:`hall_document`
    episode            3000 steps of 0.1 s (hall-32's 5 minutes: the trips do not grow)
    =================  =======================================================================

    *Our choice*, for the team-throughput study of docs/benchmarks.md; its controller is
    ``configs/controllers/baseline-hall.yaml`` (tactic slots per dock and per robot, each robot
    serving the nearest dock with freight and the nearest open box).

    Raises:
        ValueError: If ``n_robots`` is out of range.

    """
    _check(n_robots)
    if n_robots <= 32:
        width = max(14.0, round(math.sqrt(_AREA_PER_ROBOT * n_robots * 4.0 / 3.0), 1))
        height = round(width * 0.75, 1)
    else:
        width, height = 40.0, round(_AREA_PER_ROBOT * n_robots / 40.0, 1)
    length = height  # the walls the sites line run along the hall's length (y)
    n_docks = max(1, n_robots // 16)
    n_dispatch = max(1, n_robots // 32)
    n_boxes = 4 * max(1, math.ceil(n_robots / 32))
    n_chargers = max(1, n_robots // 8)
    # left wall: docks with a dispatch area after every second dock (the rest at the end)
    left: list[str] = []
    n_d = 0
    for k in range(n_docks):
        left.append("dock")
        if k % 2 == 1 and n_d < n_dispatch:
            left.append("dispatch")
            n_d += 1
    left += ["dispatch"] * (n_dispatch - n_d)
    docks: list[dict[str, Any]] = []
    dispatch: list[dict[str, Any]] = []
    for kind, y in zip(left, _along(length, len(left)), strict=True):
        if kind == "dock":
            docks.append(_dock(len(docks), y))
        else:
            dispatch.append(
                {
                    "name": f"dispatch_{len(dispatch)}",
                    "body": {"center": [0.2, y], "size": [0.4, 1.6]},
                    "drop_point": [0.55, y],
                    "facing_deg": 180.0,
                }
            )
    # right wall: boxes with a charger after every box while there are chargers
    right: list[str] = []
    n_c = 0
    for _ in range(n_boxes):
        right.append("box")
        if n_c < n_chargers:
            right.append("charger")
            n_c += 1
    right += ["charger"] * (n_chargers - n_c)
    spacing = length / len(right)
    box_side = min(1.6, round(0.8 * spacing, 2))
    boxes: list[dict[str, Any]] = []
    chargers: list[dict[str, Any]] = []
    for kind, y in zip(right, _along(length, len(right)), strict=True):
        if kind == "box":
            boxes.append(_box(len(boxes), width, y, box_side))
        else:
            chargers.append(
                {"name": f"charger_{len(chargers)}", "center": [width - 0.6, y], "radius": 0.45}
            )
    description = (
        f"Generated long hall for {n_robots} robots: {width:g} m x {height:g} m, {n_docks} "
        f"docks and {n_dispatch} dispatch areas on the left wall, {n_boxes} boxes and "
        f"{n_chargers} chargers on the right wall (hall-32's area, docks, boxes and chargers "
        "per robot; a dock-to-box trip does not grow with the team)."
    )
    return _document(
        f"longhall-gen-{n_robots}",
        description,
        n_robots,
        (width, height),
        docks,
        boxes,
        dispatch,
        chargers,
        max_cycles=3000,
        wall_chargers=True,
    )


def generated_document(name: str) -> dict[str, Any] | None:
    """Return the document of a generated scenario name, None for a name that is not one.

    Raises:
        ValueError: If the name is a generated one with a team size out of range.

    """
    m = GENERATED_HALL.fullmatch(name)
    if m is None:
        return None
    build = hall_document if m.group(1) == "hall" else long_hall_document
    return build(int(m.group(2)))


def _check(n_robots: int) -> None:
    if not 1 <= n_robots <= 1024:
        raise ValueError(f"a generated hall takes 1 to 1024 robots, got {n_robots}")


def _dock(k: int, y: float) -> dict[str, Any]:
    return {
        "name": f"dock_{k}",
        "body": {"center": [0.3, y], "size": [0.6, 1.6]},
        "pick_point": [0.65, y],
        "facing_deg": 180.0,
        "capacity": 16,
    }


def _box(k: int, width: float, y: float, side: float) -> dict[str, Any]:
    return {
        "name": f"box_{_FREIGHT[k % 4]}{k // 4}",
        "body": {"center": [width - 0.3, y], "size": [0.6, side]},
        "drop_point": [width - 0.65, y],
        "facing_deg": 0.0,
        "accepts": [_FREIGHT[k % 4]],
        "capacity": 16,
        "pickable": True,
    }


def _document(
    name: str,
    description: str,
    n_robots: int,
    size: tuple[float, float],
    docks: list[dict[str, Any]],
    boxes: list[dict[str, Any]],
    dispatch: list[dict[str, Any]],
    chargers: list[dict[str, Any]],
    max_cycles: int,
    wall_chargers: bool = False,
) -> dict[str, Any]:
    """Return a generated hall's document: its sites, plus the shelves, landmarks and the rest.

    ``wall_chargers``: the chargers stand against a wall among the sites (the long hall), so
    no wall landmark is placed beside them either.
    """
    width, height = size
    obstacles: list[dict[str, Any]] = []
    landmarks: list[dict[str, Any]] = []
    columns = [12.0 + 8.0 * k for k in range(int((width - 20.0) // 8.0) + 1) if width >= 20.0]
    rows = [6.0 * k for k in range(1, int((height - 3.0) // 6.0) + 1)]
    for i, x in enumerate(columns):
        for j, y in enumerate(rows):
            obstacles.append(
                {"kind": "rect", "name": f"shelf_{i}_{j}", "center": [x, y], "size": [4.0, 0.8]}
            )
            landmarks.append({"position": [x - 2.01, y]})
            if i + 1 < len(columns) and i % 2 == 0 and j + 1 < len(rows):
                obstacles.append(
                    {
                        "kind": "circle",
                        "name": f"pillar_{i}_{j}",
                        "center": [x + 4.0, y + 3.0],
                        "radius": 0.3,
                    }
                )
    # wall landmarks about every 5 m, except where a dock, box, dispatch body or charger is
    sites = [
        (float(c[0]), float(c[1]))
        for c in (
            *(d["body"]["center"] for d in (*docks, *boxes, *dispatch)),
            *(c["center"] for c in chargers if wall_chargers),
        )
    ]
    walls = [
        (x, y) for x in _along(width, max(2, round(width / 5.0))) for y in (0.05, height - 0.05)
    ]
    walls += [
        (x, y) for y in _along(height, max(2, round(height / 5.0))) for x in (0.05, width - 0.05)
    ]
    landmarks += [
        {"position": [x, y]}
        for x, y in walls
        if all(abs(x - sx) > 1.2 or abs(y - sy) > 1.2 for sx, sy in sites)
    ]
    return {
        "name": name,
        "description": description,
        "version": 1,
        "control": {"dt": 0.1, "max_cycles": max_cycles},
        "hall": {"size": [width, height]},
        "obstacles": obstacles,
        "docks": docks,
        "boxes": boxes,
        "dispatch": dispatch,
        "chargers": chargers,
        "landmarks": [{"id": k, **lm} for k, lm in enumerate(landmarks)],
        "freight": {
            "types": list(_FREIGHT),
            "arrival": {
                "phases": {
                    "heavy": {"rate": 0.2, "mean_duration": 300.0},
                    "normal": {"rate": 0.08, "mean_duration": 400.0},
                    "none": {"rate": 0.0, "mean_duration": 200.0},
                },
                "initial_phase": "stationary",
                "initial_queue": 2,
            },
        },
        "robots": {
            "count": n_robots,
            "types": ["kertrolbot", "kertrolbot", "kertrolbot", "yair"],
            "spawn": {"region": [[3.0, 2.0], [width - 3.0, height - 2.0]]},
        },
        "battery": {
            "capacity": 100.0,
            "drain_per_second": 0.03,
            "drain_per_metre": 0.1,
            "drain_carrying_per_second": 0.01,
            "charge_rate": 0.5,
            "initial": [0.6, 1.0],
        },
        "sensors": {"landmarks": {"range": 6.0, "fov_deg": 180.0, "slots": 4}},
    }

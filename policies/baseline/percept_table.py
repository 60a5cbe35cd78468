"""The table of the baseline controller's percepts (name, shape, units, meaning), for docs.

Every name of :data:`~policies.baseline.perception.PERCEPT_NAMES` is described here once;
``docs/percepts.md`` is generated from it (``python -m policies.baseline.percept_table
docs/percepts.md``) and ``tests/policies/test_percept_table.py`` checks that the file is up to
date, that the table holds exactly the names the controller produces, and that every percept
of a real tick has the documented shape and dtype kind. A behaviour, accomplishment function or
transition condition reading a name that is not here is refused when the controller is built
(:func:`hhamr_arch.config.check_percepts`).

Which site a role means is documented in :mod:`policies.baseline.sites` (paper 5.4 where it
says, *our choice* where it does not).
"""

from __future__ import annotations

import sys
from pathlib import Path

from policies.baseline.perception import PERCEPT_NAMES, SITE_ROLES, role_percepts

__all__ = ["PERCEPT_TABLE", "markdown", "markdown_table", "rows"]

_FIXED = """
loc_uncertainty   | float | m        | the localiser's position uncertainty sqrt(var_x + var_y)
battery           | float | fraction | battery level, 0 empty .. 1 full
on_charger        | bool  | -        | the robot stands on a charger
at_dock           | bool  | -        | at a dock's pick point, facing it
at_box            | bool  | -        | at a box's drop point, facing it
at_dispatch       | bool  | -        | the contact sensor facing the dispatch area touches it
bumper            | bool  | -        | the bumper is pressed: the chassis touches something
loaded            | float | 0/1      | the gripper holds freight
unloaded          | float | 0/1      | the gripper is empty
box_full          | bool  | -        | the box for the carried freight is full (broadcast stock)
charger_distance  | float | m        | distance to the nearest charger (= charger_goal_distance)
dock_busy         | bool  | -        | a teammate reported (by message) occupying the chosen dock
dock_blocked      | bool  | -        | dock_busy and the robot is within queue_radius of the dock
obstacle_distance | float | m        | range-sensor distance to the nearest obstacle
obstacle_bearing  | float | rad      | bearing of the nearest obstacle (robot frame)
landmark_distance | float | m        | distance to the nearest known landmark (estimated pose)
landmark_bearing  | float | rad      | bearing of the nearest known landmark (robot frame)
stock_available   | bool  | -        | a box holds stored freight to dispatch
relocation_available | bool | -      | a box is full enough to relieve into an overflow box (5.3)
"""

#: ``name -> (kind, units, meaning)`` of the percepts that are not per site role; ``kind`` is
#: ``float`` or ``bool`` (every percept has shape ``(n_envs, n_robots)``).
PERCEPT_TABLE: dict[str, tuple[str, str, str]] = {
    name: (kind, units, meaning)
    for name, kind, units, meaning in (
        (c.strip() for c in line.split("|")) for line in _FIXED.strip().splitlines()
    )
}

#: Site roles and what each means.
_ROLE_MEANING = {
    "dock": "the dock with the most freight waiting (ties: the first)",
    "box": "the box that accepts the carried freight (empty: the chosen dock's head freight)",
    "charger": "the nearest charger",
    "parking": "the robot's start pose",
    "stock": "the pickable box with the most stock (dispatching)",
    "dispatch": "the nearest dispatch area (dispatching)",
    "full_box": "the fullest box above the relocation fill level with room in an overflow box",
    "overflow": "the emptiest overflow box with room for the carried freight (relocation)",
}

#: Per-role suffix -> (units, meaning).
_SUFFIX = {
    "bearing": ("rad", "bearing of the planner's next waypoint to the {r} (robot frame)"),
    "distance": ("m", "path length left to the {r}'s staging point"),
    "goal_bearing": ("rad", "bearing from the robot centre to where it must be at the {r}"),
    "goal_distance": ("m", "distance from the robot centre to where it must be at the {r}"),
    "heading_error": ("rad", "the {r}'s facing minus the robot heading (wrapped)"),
    "heading_abs_error": ("rad", "absolute value of {role}_heading_error"),
}


def rows() -> list[tuple[str, str, str, str]]:
    """Return ``(name, dtype kind, units, meaning)`` for every percept, sorted by name."""
    out = [(n, k, u, m) for n, (k, u, m) in PERCEPT_TABLE.items()]
    for role in SITE_ROLES:
        for name in role_percepts(role):
            suffix = name[len(role) + 1 :]
            units, meaning = _SUFFIX[suffix]
            out.append((name, "float", units, meaning.format(r=role, role=role)))
    return sorted(out)


def markdown_table() -> str:
    """Return the percept table as Markdown."""
    lines = ["| percept | shape | dtype | units | meaning |", "|---|---|---|---|---|"]
    for name, kind, units, meaning in rows():
        lines.append(f"| `{name}` | `(n_envs, n_robots)` | {kind} | {units} | {meaning} |")
    return "\n".join(lines)


def markdown() -> str:
    """Return the whole of ``docs/percepts.md``."""
    roles = "\n".join(f"- `{r}`: {m}" for r, m in _ROLE_MEANING.items())
    return f"""# Percepts of the baseline controller

<!-- generated by `python -m policies.baseline.percept_table docs/percepts.md`; do not edit -->

The baseline controller (`policies.baseline.BaselineController`) turns each robot's observation
into these {len(PERCEPT_NAMES)} percepts every tick: the names a behaviour's `requires` /
`requirements()`, an accomplishment function's `input` and a transition condition's `input`
may read. Each is an array of shape `(n_envs, n_robots)`. A name that is not here is refused
when the controller is built, with the closest names (e.g. `unknown percept 'dock_distanse';
... did you mean 'dock_distance'?`).

Site roles (a behaviour's `target` / `site` parameter names one; its percepts are
`<role>_...`); which site a role means is documented in `policies/baseline/sites.py`:

{roles}

{markdown_table()}
"""


def main(argv: list[str] | None = None) -> int:
    """Write ``docs/percepts.md`` (the path given) or print it."""
    args = sys.argv[1:] if argv is None else argv
    if args:
        Path(args[0]).write_text(markdown(), encoding="utf-8")
    else:
        sys.stdout.write(markdown())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

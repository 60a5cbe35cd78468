"""Generated halls (``hall-gen-<N>``): valid for every team size, proportioned like hall-32."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_env import WarehouseCore, load_scenario
from hhamr_env.warehouse.halls import hall_document
from hhamr_env.warehouse.scenario import ScenarioError


@pytest.mark.parametrize("n", [1, 4, 16, 32, 64, 256, 1024])
def test_generated_hall_is_valid_and_keeps_hall32_proportions(n: int) -> None:
    sc = load_scenario(f"hall-gen-{n}")
    assert sc.robots.count == n
    width, height = sc.hall.size
    assert math.isclose(height / width, 0.75, abs_tol=0.01)
    if n >= 8:  # smaller teams get the minimum hall
        assert width * height / n == pytest.approx(37.5, rel=0.02)
    assert len(sc.docks) == max(1, n // 16)
    assert len(sc.boxes) == 4 * max(1, math.ceil(n / 32))
    assert len(sc.chargers) == max(1, n // 8)
    assert len(sc.dispatch) == max(1, n // 32)
    # every freight type has a box that accepts it
    assert {t for b in sc.boxes for t in b.accepts} == set(sc.freight.types)
    assert sc.control.max_cycles == round(3000 * width / 40.0)


def test_hall32_sized_generated_hall_matches_the_shipped_one() -> None:
    gen, shipped = load_scenario("hall-gen-32"), load_scenario("hall-32")
    assert gen.hall.size == pytest.approx(shipped.hall.size, abs=0.1)
    assert len(gen.docks) == len(shipped.docks)
    assert len(gen.chargers) == len(shipped.chargers)
    assert gen.freight.arrival.phases == shipped.freight.arrival.phases


@pytest.mark.parametrize("name", ["hall-gen-0", "hall-gen-2000"])
def test_out_of_range_team_is_refused_by_name(name: str) -> None:
    with pytest.raises(ScenarioError, match=rf"scenario '{name}': a generated hall takes 1 to"):
        load_scenario(name)


def test_overrides_apply_to_a_generated_hall() -> None:
    sc = load_scenario("hall-gen-16", max_cycles=100)
    assert sc.control.max_cycles == 100 and sc.source == "generated:hall-gen-16"


def test_core_steps_a_generated_hall_of_256_robots() -> None:
    core = WarehouseCore("hall-gen-256", 1, seed=0)
    obs = core.reset(seed=0)
    assert obs.shape[:2] == (1, 256)
    rng = np.random.default_rng(0)
    for _ in range(5):
        res = core.step(rng.uniform(-1, 1, (1, 256, 3)))
        assert np.isfinite(res.obs).all()
    doc = hall_document(256)
    assert len({lm["id"] for lm in doc["landmarks"]}) == len(doc["landmarks"])


@pytest.mark.parametrize("n", [4, 32, 64, 256])
def test_long_hall_keeps_the_area_per_robot_and_a_fixed_depth(n: int) -> None:
    sc = load_scenario(f"longhall-gen-{n}")
    width, height = sc.hall.size
    assert sc.robots.count == n and sc.source == f"generated:longhall-gen-{n}"
    if n >= 32:  # 40 m deep from 32 robots on: a dock-to-box trip does not grow
        assert width == 40.0
        assert width * height / n == pytest.approx(37.5, rel=0.01)
    assert len(sc.docks) == max(1, n // 16) and len(sc.dispatch) == max(1, n // 32)
    assert len(sc.boxes) == 4 * max(1, math.ceil(n / 32)) and len(sc.chargers) == max(1, n // 8)
    # docks and dispatch areas on the left wall, boxes and chargers on the right one
    assert all(d.pick_point[0] < 1.0 for d in sc.docks)
    assert all(a.drop_point[0] < 1.0 for a in sc.dispatch)
    assert all(b.drop_point[0] > width - 1.0 for b in sc.boxes)
    assert all(c.center[0] > width - 1.0 for c in sc.chargers)
    # every point of the right wall has a box of every type within four box spacings
    spacing = height / (len(sc.boxes) + min(len(sc.boxes), len(sc.chargers)))
    for t in sc.freight.types:
        ys = sorted(b.drop_point[1] for b in sc.boxes if t in b.accepts)
        assert ys
        gaps = np.diff([0.0, *ys, height])
        assert gaps.max() <= 8 * spacing + 1e-9
    assert sc.control.max_cycles == 3000


def test_long_hall_of_256_robots_steps() -> None:
    core = WarehouseCore("longhall-gen-256", 1, seed=0)
    obs = core.reset(seed=0)
    assert obs.shape[:2] == (1, 256)
    res = core.step(np.zeros((1, 256, 3)))
    assert np.isfinite(res.obs).all()

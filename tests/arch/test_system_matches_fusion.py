"""What the behaviour system fuses equals the pure functions of :mod:`hhamr_arch.fusion`.

For ``weighted_mean`` and ``composition_table`` submissions ``BehaviourSystem`` runs
``fusion.TableFusion`` on the per-submission columns its compiled structure gathered once
(``hhamr_arch.structure``); the pure ``composition_table_fusion`` runs the same class on the raw
table. So these properties check what the system compiles (a table transposed where the columns
are built fails them), and the generic path of every other registered composition function,
against the pure functions for random non-symmetric tables, random motivations and
contributions, with robots spread over two submissions of different compositions, with and
without ``skip_idle_behaviours`` (the baseline runs with it on).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hhamr_arch.behaviour import make_behaviour
from hhamr_arch.fusion import COMPOSITION_FUNCTIONS, composition_table_fusion
from hhamr_arch.hfsm import TransitionSpec
from hhamr_arch.individual import BehaviourSystem
from hhamr_arch.mission import Mission, MissionState
from hhamr_arch.submission import Submission
from tests.arch import stubs  # noqa: F401  (registers the stub behaviours)

E, R = 2, 3
COMPOSITIONS = tuple(COMPOSITION_FUNCTIONS.names())
PROPERTY = settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)


def test_every_registered_composition_function_is_covered() -> None:
    assert {"weighted_mean", "composition_table"} <= set(COMPOSITIONS)
    assert len(COMPOSITIONS) >= 5


unit = st.floats(0.0, 1.0, allow_nan=False)
signed = st.floats(-2.0, 2.0, allow_nan=False)


@st.composite
def tables(draw: st.DrawFn, n: int) -> np.ndarray:
    """A valid composition table (1 on the diagonal, entries in [0, 1]), generally not symmetric;
    entries are often exactly 0 or 1 (disjoint / fully compatible), as in the shipped YAML."""
    entry = st.one_of(st.sampled_from([0.0, 1.0]), unit)
    tab = np.array([[draw(entry) for _ in range(n)] for _ in range(n)])
    np.fill_diagonal(tab, 1.0)
    return tab


@st.composite
def cases(draw: st.DrawFn) -> dict:
    nb = draw(st.integers(2, 4))
    first = draw(st.lists(st.integers(0, nb - 1), min_size=1, max_size=nb, unique=True))
    second = draw(st.lists(st.integers(0, nb - 1), min_size=1, max_size=nb, unique=True))
    return {
        "nb": nb,
        "subs": [first, second],
        "comps": [draw(st.sampled_from(COMPOSITIONS)) for _ in range(2)],
        "tables": [draw(tables(len(first))), draw(tables(len(second)))],
        "temperature": draw(st.sampled_from([0.05, 0.1, 0.7])),
        "w": [draw(signed) for _ in range(nb)],
        "in_second": np.array(draw(st.lists(st.booleans(), min_size=E * R, max_size=E * R))),
        "seed": draw(st.integers(0, 2**16)),
        "skip_idle": draw(st.booleans()),
    }


def _system(case: dict) -> BehaviourSystem:
    behaviours = [
        make_behaviour("stub_vw", {"v_input": f"v{i}", "w": case["w"][i]}, name=f"b{i}")
        for i in range(case["nb"])
    ]
    subs = []
    for g, (idx, comp, tab) in enumerate(
        zip(case["subs"], case["comps"], case["tables"], strict=True)
    ):
        cf = COMPOSITION_FUNCTIONS.get(comp)
        subs.append(
            Submission(
                f"s{g}",
                [f"b{i}" for i in idx],
                composition=comp,
                composition_params={"temperature": case["temperature"]}
                if comp == "softmax"
                else {},
                table=tab.tolist() if cf.uses_table else None,
            )
        )
    mission = Mission(
        "m",
        [MissionState("x", submission="s0"), MissionState("y", submission="s1")],
        "x",
        [TransitionSpec("x", "y", "is_true", {"input": "go"})],
    )
    sys = BehaviourSystem(behaviours, subs, [mission], n_envs=E, n_robots=R)
    sys.skip_idle_behaviours = case["skip_idle"]
    return sys


def _expected(case: dict, g: int, m: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The pure function of submission ``g`` on its own behaviours, robot by robot."""
    idx = case["subs"][g]
    cf = COMPOSITION_FUNCTIONS.get(case["comps"][g])
    params = {"temperature": case["temperature"]} if case["comps"][g] == "softmax" else {}
    return cf(
        m[..., idx], c[..., idx], table=case["tables"][g] if cf.uses_table else None, **params
    )


@PROPERTY
@given(cases())
def test_fused_outputs_equal_the_pure_functions(case: dict) -> None:
    sys = _system(case)
    rng = np.random.default_rng(case["seed"])
    nb = case["nb"]
    go = case["in_second"].reshape(E, R)
    t = 0.0
    for _ in range(3):
        m = rng.random((E, R, nb))
        m[rng.random((E, R, nb)) < 0.2] = 0.0  # zero motivations, some all-zero rows
        v = rng.uniform(-1.0, 1.0, (E, R, nb))
        percepts = {f"v{i}": v[..., i].copy() for i in range(nb)}
        percepts["go"] = go
        out = sys.tick(percepts, t, motivation_override=m).outputs
        t += 0.1
        w = np.broadcast_to(np.asarray(case["w"]), (E, R, nb))
        for var, c in (("v", v), ("w", w)):
            exp = np.where(go, _expected(case, 1, m, c), _expected(case, 0, m, c))
            np.testing.assert_allclose(
                out[var], exp, rtol=1e-12, atol=1e-12, err_msg=f"{var} {case['comps']}"
            )


@PROPERTY
@given(
    m=st.lists(unit, min_size=2, max_size=5),
    data=st.data(),
)
def test_table_path_equals_eq3_for_non_symmetric_tables(
    m: list[float], data: st.DataObject
) -> None:
    """One submission, ``composition_table``, every robot the same: the compiled path of the
    system against ``composition_table_fusion`` (eq. 3, column of the most motivated)."""
    nb = len(m)
    tab = data.draw(tables(nb))
    c = np.array(data.draw(st.lists(signed, min_size=nb, max_size=nb)))
    behaviours = [make_behaviour("stub_vw", {"v": float(c[i])}, name=f"b{i}") for i in range(nb)]
    sub = Submission(
        "s", [f"b{i}" for i in range(nb)], composition="composition_table", table=tab.tolist()
    )
    mission = Mission("m", [MissionState("s", submission="s")], "s")
    for skip in (False, True):
        sys = BehaviourSystem(behaviours, [sub], [mission], n_envs=1, n_robots=2)
        sys.skip_idle_behaviours = skip
        override = np.broadcast_to(np.asarray(m), (1, 2, nb))
        out = sys.tick({}, 0.0, motivation_override=override).outputs["v"]
        np.testing.assert_allclose(
            out, composition_table_fusion(m, c, tab) * np.ones((1, 2)), rtol=1e-12, atol=1e-12
        )


@pytest.mark.parametrize("skip_idle", [False, True])
def test_non_symmetric_table_uses_the_column_of_the_most_motivated(skip_idle: bool) -> None:
    """The example of eq. 3 that a transposed table gets wrong: m = 0.8 / 0.4, c = +1 / -1,
    table [[1, 0], [1, 1]]: column 0 gives (0.8 - 0.4) / 1.2 = 1/3 (row 0 would give 1.0)."""
    a = make_behaviour("stub_vw", {"motivation": 0.8, "v": 1.0}, name="a")
    b = make_behaviour("stub_vw", {"motivation": 0.4, "v": -1.0}, name="b")
    sub = Submission("s", ["a", "b"], composition="composition_table", table=[[1, 0], [1, 1]])
    sys = BehaviourSystem([a, b], [sub], [Mission("m", [MissionState("s", submission="s")], "s")])
    sys.skip_idle_behaviours = skip_idle
    assert sys.tick({}, 0.0).outputs["v"][0, 0] == pytest.approx(1.0 / 3.0)
    assert composition_table_fusion([0.8, 0.4], [1.0, -1.0], [[1, 0], [1, 1]]) == pytest.approx(
        1.0 / 3.0
    )

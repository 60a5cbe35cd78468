from __future__ import annotations

import math

import numpy as np
import pytest

from hhamr_arch.coordination import (
    N_MESSAGE_FIELDS,
    NEVER_RECEIVED,
    CommunicationChannel,
    CommunicationConfig,
    CoordinationConfigError,
    MessageField,
    make_messages,
)


def _msgs(e: int, r: int, tick: int, x=None, alive=True, battery=1.0) -> np.ndarray:
    xx = np.zeros((e, r)) if x is None else np.broadcast_to(np.asarray(x, float), (e, r))
    return make_messages(
        x=xx, y=np.zeros((e, r)), timestamp=float(tick), alive=alive, battery=battery, load=tick
    )


def test_make_messages_packs_fields():
    m = make_messages(x=[[1.0, 2.0]], y=[[3.0, 4.0]], battery=[[0.5, 0.25]], mission=2)
    assert m.shape == (1, 2, N_MESSAGE_FIELDS)
    assert m[0, 1, MessageField.Y] == 4.0
    assert m[0, 0, MessageField.BATTERY] == 0.5
    assert (m[..., MessageField.MISSION] == 2).all()
    assert (m[..., MessageField.ALIVE] == 1).all()
    with pytest.raises(ValueError, match="battery"):
        make_messages(x=np.zeros((1, 2)), y=np.zeros((1, 2)), battery=np.zeros(3))
    with pytest.raises(ValueError, match="n_envs, n_robots"):
        make_messages(x=np.zeros(2), y=np.zeros(2))


def test_loss_rate_matches_probability():
    e, r, p, ticks = 64, 4, 0.3, 200
    ch = CommunicationChannel(e, r, loss_probability=p, rng=np.random.default_rng(7))
    delivered = 0
    for t in range(ticks):
        ch.step(_msgs(e, r, t))
        delivered += int(ch.delivered.sum())
    links = ticks * e * r * (r - 1)  # off-diagonal links only
    frac = delivered / links
    # 153,600 Bernoulli(0.7) trials: std of the fraction is sqrt(0.21 / 153600) = 0.0012.
    assert abs(frac - (1 - p)) < 0.01
    assert not ch.delivered[:, np.arange(r), np.arange(r)].any()  # no self links


def test_latency_is_exact():
    e, r, lat = 2, 3, 3
    ch = CommunicationChannel(e, r, latency_ticks=lat)
    for t in range(10):
        inbox = ch.step(_msgs(e, r, t))
        off = ~np.eye(r, dtype=bool)
        if t < lat:
            assert not inbox.known[:, off].any()
            assert np.isnan(inbox.messages[:, off]).all()
        else:
            # The copy held at tick t was sent at t - 3 (timestamps equal ticks here).
            assert (inbox.messages[:, off][..., MessageField.TIMESTAMP] == t - lat).all()
            assert (inbox.age_ticks[:, off] == lat).all()
        # own message always current
        diag = np.arange(r)
        assert (inbox.messages[:, diag, diag, MessageField.TIMESTAMP] == t).all()
        assert (inbox.age_ticks[:, diag, diag] == 0).all()


def test_latency_with_loss_ages_never_below_latency():
    ch = CommunicationChannel(
        8, 4, latency_ticks=2, loss_probability=0.5, rng=np.random.default_rng(1)
    )
    for t in range(50):
        inbox = ch.step(_msgs(8, 4, t))
    off = ~np.eye(4, dtype=bool)
    ages = inbox.age_ticks[:, off]
    assert (ages[ages >= 0] >= 2).all()
    assert (ages > 2).any()  # some links lost their latest messages


def test_range_limit():
    # Robots at x = 0, 10, 20.5 with a 10 m range: 0<->1 exactly at range (kept, <=),
    # 1<->2 at 10.5 m and 0<->2 at 20.5 m are out of range.
    ch = CommunicationChannel(1, 3, range_m=10.0)
    inbox = ch.step(_msgs(1, 3, 0, x=[0.0, 10.0, 20.5]))
    expected = np.array([[True, True, False], [True, True, False], [False, False, True]])
    np.testing.assert_array_equal(inbox.known[0], expected)
    # With explicit (true) positions the range uses those, not the estimates.
    ch2 = CommunicationChannel(1, 3, range_m=10.0)
    inbox = ch2.step(
        _msgs(1, 3, 0, x=[0.0, 10.0, 20.5]),
        positions=np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]]),
    )
    assert inbox.known.all()


def test_dead_robot_stops_sending():
    e, r = 1, 3
    ch = CommunicationChannel(e, r)
    for t in range(10):
        alive = np.array([[True, t < 5, True]])
        battery = np.array([[1.0, 1.0, 0.0 if t >= 7 else 1.0]])
        inbox = ch.step(_msgs(e, r, t, alive=alive, battery=battery))
    # robot 1 last sent at tick 4, robot 2 (battery out) at tick 6
    assert inbox.sent_tick[0, 0, 1] == 4 and inbox.sent_tick[0, 2, 1] == 4
    assert inbox.sent_tick[0, 0, 2] == 6 and inbox.sent_tick[0, 1, 2] == 6
    assert inbox.age_ticks[0, 0, 1] == 9 - 4
    assert inbox.messages[0, 0, 1, MessageField.ALIVE] == 1.0  # last copy said alive
    assert inbox.sent_tick[0, 1, 0] == 9  # the dead robot still listens


def test_own_message_known_even_when_everything_is_lost():
    ch = CommunicationChannel(2, 3, loss_probability=1.0, rng=np.random.default_rng(0))
    for t in range(3):
        inbox = ch.step(_msgs(2, 3, t))
    np.testing.assert_array_equal(inbox.known, np.broadcast_to(np.eye(3, dtype=bool), (2, 3, 3)))


def test_deterministic_given_seed_and_reset():
    def run(seed: int) -> np.ndarray:
        ch = CommunicationChannel(4, 4, loss_probability=0.4, latency_ticks=1)
        ch.reset(np.random.default_rng(seed))
        out = []
        for t in range(30):
            out.append(ch.step(_msgs(4, 4, t)).sent_tick.copy())
        return np.stack(out)

    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_envs_clears_only_those_envs():
    ch = CommunicationChannel(2, 2)
    ch.step(_msgs(2, 2, 0))
    ch.reset_envs(np.array([True, False]))
    inbox = ch.inbox()
    assert not inbox.known[0, 0, 1] and inbox.known[1, 0, 1]
    assert inbox.sent_tick[0, 0, 1] == NEVER_RECEIVED


def test_inbox_views_are_read_only():
    ch = CommunicationChannel(1, 2)
    inbox = ch.step(_msgs(1, 2, 0))
    with pytest.raises(ValueError):
        inbox.messages[0, 0, 0, 0] = 5.0
    kept = inbox.copy()
    ch.step(_msgs(1, 2, 1))
    assert kept.messages[0, 0, 1, MessageField.TIMESTAMP] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"loss_probability": 1.5}, "loss_probability"),
        ({"latency_ticks": -1}, "latency_ticks"),
        ({"latency_ticks": 1.5}, "latency_ticks"),
        ({"range_m": 0.0}, "range_m"),
    ],
)
def test_bad_arguments_are_named(kwargs, needle):
    with pytest.raises(CoordinationConfigError, match=needle):
        CommunicationChannel(1, 2, **kwargs)


def test_wrong_shape_and_missing_rng():
    ch = CommunicationChannel(1, 2, loss_probability=0.1)
    with pytest.raises(ValueError, match="make_messages"):
        ch.step(np.zeros((1, 3, N_MESSAGE_FIELDS)))
    with pytest.raises(RuntimeError, match="reset"):
        ch.step(_msgs(1, 2, 0))


def test_from_config():
    ch = CommunicationChannel.from_config(CommunicationConfig(latency_ticks=2), 3, 4)
    assert ch.latency_ticks == 2 and math.isinf(ch.range_m)


def _scene(rng: np.random.Generator, e: int, r: int, tick: int) -> tuple[np.ndarray, np.ndarray]:
    pos = rng.uniform(0.0, 60.0, (e, r, 2))
    alive = rng.random((e, r)) > 0.1
    msgs = make_messages(
        x=pos[..., 0], y=pos[..., 1], timestamp=float(tick), load=tick, alive=alive
    )
    return msgs, pos + rng.normal(0.0, 0.5, pos.shape)  # true positions differ from estimates


@pytest.mark.parametrize("latency", [0, 2])
def test_sparse_links_deliver_exactly_what_the_dense_path_delivers(latency):
    e, r, range_m = 3, 40, 15.0
    dense = CommunicationChannel(e, r, range_m=range_m, latency_ticks=latency, sparse=False)
    sparse = CommunicationChannel(e, r, range_m=range_m, latency_ticks=latency, sparse=True)
    assert sparse.sparse and not dense.sparse
    rng = np.random.default_rng(3)
    some_delivered = 0
    for t in range(12):
        msgs, pos = _scene(rng, e, r, t)
        payload = rng.normal(size=(e, r, 2))
        a = dense.step(msgs, positions=pos, payload=payload)
        b = sparse.step(msgs, positions=pos, payload=payload)
        np.testing.assert_array_equal(dense.delivered, sparse.delivered)
        np.testing.assert_array_equal(a.known, b.known)
        np.testing.assert_array_equal(a.sent_tick, b.sent_tick)
        np.testing.assert_array_equal(a.messages, b.messages)  # NaN == NaN here
        np.testing.assert_array_equal(a.payload, b.payload)
        some_delivered += int(sparse.delivered.sum())
        if t == 6:  # an auto-reset of one env drops its in-flight links on both paths
            mask = np.array([False, True, False])
            dense.reset_envs(mask)
            sparse.reset_envs(mask)
    off = e * r * (r - 1) * (12 - latency)
    assert 0 < some_delivered < off / 2  # the range limit matters in this scene


def test_sparse_loss_rate_matches_the_dense_one():
    e, r, p, ticks = 2, 150, 0.3, 30
    rng = np.random.default_rng(5)
    pos = rng.uniform(0.0, 80.0, (e, r, 2))
    msgs = make_messages(x=pos[..., 0], y=pos[..., 1])
    rates = []
    for sparse in (False, True):
        ch = CommunicationChannel(
            e, r, range_m=20.0, loss_probability=p, rng=np.random.default_rng(9), sparse=sparse
        )
        in_range = CommunicationChannel(e, r, range_m=20.0, sparse=sparse)
        in_range.step(msgs)
        n_links = int(in_range.delivered.sum())
        got = 0
        for _ in range(ticks):
            ch.step(msgs)
            got += int(ch.delivered.sum())
            assert not (ch.delivered & ~in_range.delivered).any()  # only links in range
        rates.append(1.0 - got / (ticks * n_links))
    # ~2 x 150 x 149 x 0.16 x 30 = 2e5 Bernoulli(0.3) trials each: std of a rate ~0.001.
    assert abs(rates[0] - p) < 0.01 and abs(rates[1] - p) < 0.01
    assert abs(rates[0] - rates[1]) < 0.01


def test_sparse_path_is_chosen_by_team_size_and_range():
    from hhamr_arch.coordination.communication import SPARSE_MIN_ROBOTS

    assert not CommunicationChannel(1, SPARSE_MIN_ROBOTS - 1, range_m=40.0).sparse
    assert CommunicationChannel(1, SPARSE_MIN_ROBOTS, range_m=40.0).sparse
    assert not CommunicationChannel(1, SPARSE_MIN_ROBOTS).sparse  # every pair in range
    with pytest.raises(CoordinationConfigError, match="sparse=True needs a finite range_m"):
        CommunicationChannel(1, 4, sparse=True)


def test_sparse_links_skip_robots_at_unknown_positions_as_the_dense_path_does():
    e, r = 2, 30
    rng = np.random.default_rng(11)
    pos = rng.uniform(0.0, 30.0, (e, r, 2))
    pos[0, 3] = np.nan
    pos[1, 7, 0] = np.inf
    msgs = make_messages(x=pos[..., 0], y=pos[..., 1])
    dense = CommunicationChannel(e, r, range_m=10.0, sparse=False)
    sparse = CommunicationChannel(e, r, range_m=10.0, sparse=True)
    with np.errstate(invalid="ignore"):
        dense.step(msgs)
    sparse.step(msgs)
    np.testing.assert_array_equal(dense.delivered, sparse.delivered)
    assert not sparse.delivered[0, 3].any() and not sparse.delivered[1, :, 7].any()
    assert sparse.delivered.sum() > 0

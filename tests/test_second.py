"""The crowd steering's second prediction (gwac.online.second, STEER_SECOND)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gwac
from gwac.online.context import DynamicContext
from gwac.online.kinds import RunStatus
from gwac.online.route import Sensed
from gwac.online.second import SecondPrediction
from gwac.online.strategy import STEER_SECOND, GwacStrategy

SQ = np.array([[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]])


def _reference(history: list[Sensed], window=1.2, lead=1.2, decay=0.7, min_dv=0.02):
    """The second prediction after ``history`` (one person's sensings in order), from the
    whole history: no pruning, plain loops."""

    def at(h, s):
        ok = [o for o in h if o.t <= s + 1e-9]
        return ok[-1] if ok else None

    def mean(h, s):
        a, b = at(h, s), at(h, s - window)
        if a is None or b is None:
            return None
        return (a.position(s) - b.position(s - window)) / window

    ek = em = 0.0
    n = 0
    for i, ob in enumerate(history):
        before = history[:i]
        s = ob.t - lead
        past, vm = at(before, s), mean(before, s)
        if past is None or vm is None:
            continue
        ek = decay * ek + float(np.sum((past.position(ob.t) - ob.q) ** 2))
        em = decay * em + float(np.sum((past.position(s) + vm * lead - ob.q) ** 2))
        n += 1
    last = history[-1]
    vm = mean(history, last.t)
    if (n < 2 or not em < ek or last.stopped or vm is None or not np.any(vm)
            or np.hypot(*(vm - last.v)) < min_dv):
        return None
    return vm


@st.composite
def _tracks(draw):
    """One person's sensings: increasing times (gaps 0.1-1.5 s), each at the place the
    last one predicted, a velocity drawn near a walking one."""
    n = draw(st.integers(2, 30))
    gaps = draw(st.lists(st.sampled_from([0.1, 0.2, 0.4, 0.4, 0.4, 0.8, 1.5]),
                         min_size=n, max_size=n))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    jitter = draw(st.sampled_from([0.0, 0.05, 0.2, 1.0]))
    t, q = 0.0, rng.uniform(-5, 5, 2)
    base = rng.uniform(-1.5, 1.5, 2)
    out = []
    for g in gaps:
        v = base + rng.normal(0.0, jitter, 2) if rng.random() > 0.1 else np.zeros(2)
        out.append(Sensed(0, t, q.copy(), v, SQ))
        q = q + v * g
        t = round(t + g, 9)
    return out


@settings(max_examples=150, deadline=None)
@given(_tracks())
def test_second_prediction_matches_a_plain_reference(track):
    sp = SecondPrediction()
    for i, ob in enumerate(track):
        got = sp.extra([ob])
        want = _reference(track[:i + 1])
        if want is None:
            assert got == []
        else:
            (g,) = got
            assert g.index == ob.index and g.t == ob.t and g.shape is ob.shape
            assert np.array_equal(g.q, ob.q)
            np.testing.assert_allclose(g.v, want, rtol=0, atol=1e-12)
            assert sp.extra([ob])[0] is g  # the same object while the sensing is
    # what is kept is short: no more than the last few seconds
    h = sp._people[0].history
    assert len(h) == 1 or h[1].t > track[-1].t - 1.2 - 1.2 - 1.0 - 1.5 - 1e-9


def test_jitter_gets_a_second_prediction_and_a_turn_does_not():
    rng = np.random.default_rng(3)
    p = np.column_stack([0.4 * np.arange(31), rng.normal(0.0, 0.03, 31)])
    sp = SecondPrediction()
    seconds = [sp.extra([Sensed(0, 0.4 * k, p[k], (p[k + 1] - p[k]) / 0.4, SQ)])
               for k in range(30)]
    assert sum(1 for s in seconds if s) >= 15
    for s in seconds:
        for g in s:  # the mean of a jittered straight walk: close to (1, 0)
            assert abs(g.v[0] - 1.0) < 0.1 and abs(g.v[1]) < 0.1
    sp, q = SecondPrediction(), np.zeros(2)
    for k in range(30):
        v = np.array([np.cos(0.3 * k), np.sin(0.3 * k)])
        assert sp.extra([Sensed(0, 0.4 * k, q.copy(), v, SQ)]) == []
        q = q + 0.4 * v
    sp.reset()
    assert sp._people == {}


def test_no_second_prediction_for_a_person_standing_or_starting_off():
    # walks with jitter (a second prediction), stops: none while it stands (its mean
    # would be a walker going on from where it stands); starts off after 2.4 s or more
    # of standing: its mean is zero, none either (it would be a person standing, and the
    # steering replans round people standing)
    rng = np.random.default_rng(0)
    p = np.column_stack([0.4 * np.arange(16), rng.normal(0.0, 0.03, 16)])
    sp = SecondPrediction()
    for k in range(15):
        walking = sp.extra([Sensed(0, 0.4 * k, p[k], (p[k + 1] - p[k]) / 0.4, SQ)])
    assert len(walking) == 1 and walking[0].v[0] > 0.9
    stand = Sensed(0, 6.0, p[15].copy(), np.zeros(2), SQ, stopped_since=6.0)
    assert sp.extra([stand]) == [] and sp.extra([stand]) == []
    off = Sensed(0, 10.0, p[15].copy(), np.array([1.0, 0.0]), SQ)
    assert sp.extra([off]) == []
    # and the plain reference agrees
    assert _reference([*sp._people[0].history]) is None


def _benchmark_scene(seed: int, name: str):
    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    import crowds

    spec = next(s for s in crowds.scene_specs(48, seed) if s["name"] == name)
    return crowds.make_scene(spec)


class _Recorder:
    name = "gwac"

    def __init__(self, inner: GwacStrategy):
        self.inner, self.used = inner, 0

    def decide(self, t, route, known):
        d = self.inner.decide(t, route, known)
        sp = self.inner._second
        if sp is not None and d.steering:
            self.used += sum(1 for ob in known
                             if (p := sp._people.get(ob.index)) and p.made_for is ob)
        return d


def test_the_second_prediction_is_an_option():
    scn = _benchmark_scene(0, "groups-s0-c4-t22-across")
    ctx = DynamicContext.from_problem(scn)
    assert STEER_SECOND is True and GwacStrategy(ctx)._second is not None
    assert GwacStrategy(ctx, second=False)._second is None
    assert GwacStrategy(ctx, crowd=None)._second is None  # no crowd, no steering


@pytest.mark.parametrize("seed,name", [(0, "groups-s0-c6-t34-along"),
                                       (2, "groups-s2-c7-t22-across")])
def test_predicting_jittering_people_twice_keeps_their_margins(seed, name):
    scn = _benchmark_scene(seed, name)
    runs, used = {}, {}
    for second in (False, True):
        rec = _Recorder(GwacStrategy(DynamicContext.from_problem(scn),
                                     second=second))
        runs[second], used[second] = gwac.simulate(scn, strategy=rec), rec.used
    # with the sensed velocities alone (0.10.0) the robot went into people's margins here
    assert runs[False].audit.avoidable
    run = runs[True]
    assert used[True] > 0 and used[False] == 0
    assert run.status is RunStatus.REACHED
    assert np.allclose(run.trajectory[-1, 1:], scn.robot.goal)
    assert not run.audit.avoidable, run.audit.avoidable

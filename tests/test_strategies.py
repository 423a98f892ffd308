"""The strategy interface: named strategies, custom ones, and the ``gwac-steer`` hybrid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gwac
from gwac.errors import OptionError
from gwac.online.decision import Decision
from gwac.online.kinds import DecisionKind, EventKind, RunStatus
from gwac.online.strategy import STRATEGIES, GwacStrategy, SteerStrategy, make_strategy

DATA = Path(__file__).parent / "data"


def test_every_named_strategy_drives_the_paper_scene_to_its_goal_with_a_clean_audit():
    scn = gwac.load_scenario("fig5")
    from gwac.online.orca import missing

    for name in STRATEGIES:
        if name == "orca" and missing():
            continue
        run = gwac.simulate(scn, method="exact", strategy=name)
        assert run.status is RunStatus.REACHED and run.audit.ok, name
        assert run.strategy == name and run.to_dict()["strategy"] == name


def test_an_unknown_strategy_is_an_option_error_and_the_cli_refuses_it(capsys):
    with pytest.raises(OptionError, match="unknown strategy 'tabu'"):
        gwac.simulate(gwac.load_scenario("fig5"), method="exact", strategy="tabu")
    from gwac.cli import main

    assert main(["simulate", "fig5", "--strategy", "tabu"]) == 2
    err = capsys.readouterr().err
    assert "--strategy" in err and len(err.strip().splitlines()) == 1


def test_a_strategy_object_of_ones_own_drives_the_robot():
    class Crawl:
        """Creeps along the route at half the cruise speed, one period at a time."""

        name = "crawl"

        def __init__(self, ctx):
            self.ctx = ctx
            self.calls = 0

        def decide(self, t, route, known):
            self.calls += 1
            v = 0.5 * self.ctx.speed
            s = min(route.length, v * self.ctx.period)
            knots = np.array([[0.0, t], [s, t + s / v]])
            return Decision(DecisionKind.CRUISE, route, knots, speed=v, until=t + s / v)

    scn = gwac.load_scenario("fig5")
    ctx = gwac.online.DynamicContext.from_problem(scn)
    crawl = Crawl(ctx)
    run = gwac.simulate(scn, method="exact", strategy=crawl)
    assert run.status is RunStatus.REACHED and run.strategy == "crawl"
    assert run.arrival_time_s == pytest.approx(run.plan.length / (0.5 * scn.robot.speed))
    assert crawl.calls > 10
    with pytest.raises(OptionError, match="needs a 'name' and a 'decide'"):
        make_strategy(object(), ctx)


def test_gwac_steer_is_gwac_where_gwac_only_cruises_and_accelerates():
    # the built-in Environment 1: up to the first wait of the W/A C run, both strategies make
    # the same decisions (cruise, accelerate), so the trajectories agree row for row
    scn = gwac.load_scenario("env1")
    a = gwac.simulate(scn, method="exact")
    b = gwac.simulate(scn, method="exact", strategy="gwac-steer")
    assert b.status is RunStatus.REACHED and b.audit.ok
    first_wait = next(e["t"] for e in a.events if e["kind"] == EventKind.WAIT)
    ta, tb = a.trajectory, b.trajectory
    before = ta[ta[:, 0] < first_wait]
    assert len(before) >= 2
    np.testing.assert_allclose(tb[:len(before)], before)
    # where W/A C waits, gwac-steer does not stand that long
    assert b.total_wait_s < a.total_wait_s


def test_gwac_steer_holds_before_a_person_standing_in_the_only_door():
    # W/A C's answer to a standing obstacle (stand, try again) is kept: steering would only
    # push the robot along the wall
    scn = gwac.load_scenario(DATA / "online" / "door1.yaml")
    run = gwac.simulate(scn, strategy="gwac-steer")
    assert run.status is RunStatus.REACHED and run.audit.ok
    t = run.trajectory
    assert t[np.flatnonzero(t[:, 1] > 10.0)[0], 0] > 20.0


@pytest.mark.parametrize("name", ["false-reached.json", "crowd-contact.json"])
def test_gwac_steer_in_real_crowds_reaches_without_an_avoidable_violation(name):
    scn = gwac.load_scenario(DATA / name)
    run = gwac.simulate(scn, method="exact", strategy="gwac-steer")
    assert run.status is RunStatus.REACHED
    assert not run.audit.avoidable, run.audit.avoidable
    straight = np.hypot(*(np.asarray(scn.robot.goal) - scn.robot.start)) / scn.robot.speed
    w = gwac.simulate(scn, method="exact")
    assert run.arrival_time_s < w.arrival_time_s  # faster than the paper's rules here
    assert run.arrival_time_s < 2.0 * straight


def test_strategies_are_made_from_the_context():
    ctx = gwac.online.DynamicContext.from_problem(gwac.load_scenario("fig5"))
    assert isinstance(make_strategy("gwac", ctx), GwacStrategy)
    s = make_strategy("gwac-steer", ctx)
    assert isinstance(s, SteerStrategy) and s.ctx is ctx


def test_the_command_line_offers_every_named_strategy():
    from gwac.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    simulate = sub.choices["simulate"]
    strategy = next(a for a in simulate._actions if a.dest == "strategy")
    assert tuple(strategy.choices) == tuple(STRATEGIES)

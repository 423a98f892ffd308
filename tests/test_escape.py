"""The space-time way out (gwac.online.escape): every way it returns passes the exact audit."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gwac.evaluation import audit
from gwac.geometry.predicates import segments_free
from gwac.online.context import DynamicContext
from gwac.online.escape import ESCAPE_FINE_GRID, escape_path
from gwac.online.route import Sensed
from gwac.scenario import scenario_from_dict

HEXAGON = [[0.4 * np.cos(a), 0.4 * np.sin(a)] for a in np.arange(6) * np.pi / 3]


def _scene(pos, obstacles, statics, margin=0.5, goal=(11.5, 11.5), period=0.1,
           max_speed=2.0, shape=HEXAGON, world=(0, 0, 12, 12)):
    """A 12 x 12 m world; ``obstacles``: (start, velocity) of ``shape`` on one straight leg."""
    return scenario_from_dict({
        "version": 1, "world": list(world), "margin": margin, "enlarge": "offset",
        "robot": {"start": list(pos), "goal": list(goal), "speed": min(1.0, max_speed),
                  "max_speed": max_speed, "sensor_range": 30.0},
        "static_obstacles": statics,
        "dynamic_obstacles": [{"shape": shape, "start": list(q),
                               "legs": [{"velocity": list(v), "duration": 60.0}]}
                              for q, v in obstacles],
        "planner": {"method": "exact", "dynamic": {"sensing_period": period}},
    })


def _known(scn):
    return [Sensed(index=i, t=0.0, q=np.asarray(o.start, float),
                   v=np.asarray(o.legs[0].velocity, float), shape=np.asarray(o.shape, float))
            for i, o in enumerate(scn.dynamic_obstacles)]


def _check_way(scn, ctx, way, pos, substeps=1):
    assert way[0].tolist() == [0.0, *map(float, pos)]
    dt = np.diff(way[:, 0])
    assert np.allclose(dt, ctx.period / substeps)
    speed = np.hypot(*np.diff(way[:, 1:], axis=0).T) / dt
    assert speed.max() <= ctx.max_speed * (1 + 1e-9)
    report = audit(scn, way)
    assert report.ok, report.violations  # the margin kept from everyone, statics too
    if ctx.static_packed.count:  # and out of the enlarged static obstacles, the robot's model
        assert segments_free(way[:-1, 1:], way[1:, 1:], ctx.static_packed, ctx.tol).all()


coords = st.floats(1.0, 11.0, allow_nan=False)
# people around the robot walking at it, off by up to 0.5 rad: tight ways out, where a
# search that kept less than the margin between its steps would be caught by the audit
closing = st.tuples(st.floats(0.0, 2 * np.pi), st.floats(1.2, 4.0), st.floats(0.3, 2.5),
                    st.floats(-0.5, 0.5))
TRIANGLE = [[0.01, 0.0], [-0.005, 0.008], [-0.005, -0.008]]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.tuples(coords, coords), st.lists(closing, min_size=1, max_size=7), st.booleans(),
       st.sampled_from([1, 2, 3, 4]), st.sampled_from([2.0, ESCAPE_FINE_GRID]))
def test_every_way_out_keeps_the_margin_by_the_exact_audit(pos, people, wall, sub, grid):
    statics = [[[7.0, 2.0], [8.0, 2.0], [8.0, 10.0], [7.0, 10.0]]] if wall else []
    assume(not (wall and 6.4 <= pos[0] <= 8.6 and 1.4 <= pos[1] <= 10.6))
    obstacles = [((pos[0] + r * np.cos(a), pos[1] + r * np.sin(a)),
                  (-v * np.cos(a + e), -v * np.sin(a + e))) for a, r, v, e in people]
    scn = _scene(pos, obstacles, statics)
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, pos, _known(scn), substeps=sub, grid=grid)
    if way is not None:
        _check_way(scn, ctx, way, pos, sub)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.0, 2 * np.pi), st.floats(0.05, 0.6), st.floats(0.5, 2.0),
       st.sampled_from([0.1, 0.5, 0.99]), st.sampled_from([1, 3, 4]),
       st.sampled_from([2.0, ESCAPE_FINE_GRID]))
def test_ways_round_a_static_corner_stay_out_of_the_enlarged_obstacle(a, gap, speed, period,
                                                                      sub, grid):
    # the robot just off a corner of a square (enlarged by 0.5), a person coming at it from
    # the open side: long steps between cell centres could cut the corner
    square = [[5.0, 5.0], [7.0, 5.0], [7.0, 7.0], [5.0, 7.0]]
    c = np.array([7.5, 7.5]) + gap * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)])
    q = c + 2.5 * np.array([np.cos(a), np.sin(a)])
    scn = _scene(tuple(c), [(tuple(q), tuple(-speed * np.array([np.cos(a), np.sin(a)])))],
                 [square], period=period)
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, c, _known(scn), target=(6.0, 11.0), substeps=sub, grid=grid)
    if way is not None:
        _check_way(scn, ctx, way, c, sub)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([0.25, 0.5, 0.99]), st.floats(0.2, 2.0), st.floats(-0.3, 0.3),
       st.floats(0.5, 4.0), st.floats(0.5, 3.0), st.floats(-0.4, 0.4),
       st.sampled_from([1, 2, 3, 4]), st.sampled_from([2.0, ESCAPE_FINE_GRID]))
def test_long_steps_and_fast_small_people_keep_the_margin(period, vmax, dy, speed, d, e, sub,
                                                          grid):
    # a small person passing fast within a step of the robot: the bound between the steps
    # (and at the end of the first) is what keeps the margin here
    pos = (20.0, 20.0)
    people = [((20.0 - d - speed * period, 20.0 + dy),
               (speed * np.cos(e), speed * np.sin(e)))]
    scn = _scene(pos, people, [], margin=0.2, period=period, max_speed=vmax,
                 shape=TRIANGLE, world=(0, 0, 40, 40), goal=(39.0, 39.0))
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, pos, _known(scn), target=pos, substeps=sub, grid=grid)
    if way is not None:
        _check_way(scn, ctx, way, pos, sub)


def test_a_fast_person_just_beyond_the_horizon_is_counted_for_the_whole_search():
    # a period of 0.99 s gives 3 steps, 2.97 s: a person at 4 m/s that reaches the robot in
    # 2.9 s counts (the search runs its whole steps, not just ESCAPE_HORIZON)
    pos = (20.0, 20.0)
    scn = _scene(pos, [((20.0 - 0.4 - 0.5 - 4.0 * 2.9, 20.0), (4.0, 0.0))], [], period=0.99,
                 max_speed=0.5, world=(0, 0, 40, 40), goal=(39.0, 39.0))
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, pos, _known(scn), target=pos)
    if way is not None:
        _check_way(scn, ctx, way, pos)


def test_a_way_out_between_a_wall_and_a_row_walking_past_keeps_out_of_both():
    # the robot stands 1.2 m left of a wall (enlarged: 0.7 m of room); a row of three people
    # walks down past its left, 1.5 m away
    row = [((4.0, y), (0.0, -1.0)) for y in (5.0, 6.0, 7.0)]
    pos = (5.3, 6.0)
    scn = _scene(pos, row, [[[6.5, 0.0], [12.0, 0.0], [12.0, 12.0], [6.5, 12.0]]],
                 goal=(1.0, 1.0))
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, pos, _known(scn))
    assert way is not None
    _check_way(scn, ctx, way, pos)


def test_nothing_around_means_a_way_that_stays_near():
    scn = _scene((6.0, 6.0), [((1.0, 1.0), (0.0, 0.0))], [])
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, (6.0, 6.0), _known(scn), target=(6.0, 6.0))
    assert way is not None and np.hypot(*(way[:, 1:] - 6.0).T).max() < 5.0
    _check_way(scn, ctx, way, (6.0, 6.0))


@pytest.mark.parametrize("period", [0.3, 1.5, 4.0])
def test_a_way_in_substeps_covers_two_sensing_periods(period):
    # the robot drives a way's first period and decides again at the next: even where the
    # horizon is shorter than two long periods, a way in quarter periods reaches that far
    scn = _scene((6.0, 6.0), [((1.0, 1.0), (0.3, 0.0))], [], period=period, max_speed=0.5)
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, (6.0, 6.0), _known(scn), substeps=4)
    assert way is not None and way[-1, 0] >= max(2.0, 2 * period) - 1e-9
    _check_way(scn, ctx, way, (6.0, 6.0), 4)


def test_no_finer_search_whose_stencils_would_not_fit_its_grid():
    # a slow robot (cells of 0.0375 m at quarter periods) beside a 30 m bar: the stencil
    # would be ~1600 cells across, wider than the grid (325): no third search
    from gwac.online.escape import _stencils_fit

    bar = [[-15.0, -0.1], [15.0, -0.1], [15.0, 0.1], [-15.0, 0.1]]
    scn = _scene((6.0, 6.0), [((6.0, 3.0), (0.0, 1.0))], [], max_speed=0.3, shape=bar,
                 world=(0, 0, 40, 40), goal=(39.0, 39.0))
    ctx = DynamicContext.from_problem(scn)
    assert not _stencils_fit(ctx, _known(scn), 4)
    small = _scene((6.0, 6.0), [((6.0, 3.0), (0.0, 1.0))], [], max_speed=5.0)
    assert _stencils_fit(DynamicContext.from_problem(small), _known(small), 4)


def test_a_robot_already_inside_a_margin_gets_no_way():
    scn = _scene((6.0, 6.0), [((6.6, 6.0), (0.0, 0.0))], [])
    ctx = DynamicContext.from_problem(scn)
    assert escape_path(ctx, 0.0, (6.0, 6.0), _known(scn)) is None


def test_a_robot_boxed_in_by_people_closing_in_gets_no_way():
    # eight people at 2 m around it walk at it at 2 m/s: within 0.6 s nothing is left
    ring = [((6.0 + 2.5 * np.cos(a), 6.0 + 2.5 * np.sin(a)),
             (-2.0 * np.cos(a), -2.0 * np.sin(a))) for a in np.arange(8) * np.pi / 4]
    scn = _scene((6.0, 6.0), ring, [])
    ctx = DynamicContext.from_problem(scn)
    assert escape_path(ctx, 0.0, (6.0, 6.0), _known(scn)) is None


def test_a_way_kept_with_spare_clearance_passes_the_audit_of_the_wider_margin():
    people = [((6.0 + 2.5 * np.cos(a), 6.0 + 2.5 * np.sin(a)),
               (-1.0 * np.cos(a + 0.3), -1.0 * np.sin(a + 0.3))) for a in (0.0, 2.0, 4.0)]
    scn = _scene((6.0, 6.0), people, [])
    ctx = DynamicContext.from_problem(scn)
    way = escape_path(ctx, 0.0, (6.0, 6.0), _known(scn), extra=0.1)
    assert way is not None
    _check_way(_scene((6.0, 6.0), people, [], margin=0.6), ctx, way, (6.0, 6.0))


def test_the_rest_of_the_last_way_is_kept_while_it_stays_clear():
    from gwac.online.escape import _still_clear

    people = [((6.0 + 2.5 * np.cos(a), 6.0 + 2.5 * np.sin(a)),
               (-1.0 * np.cos(a + 0.3), -1.0 * np.sin(a + 0.3))) for a in (0.0, 2.0, 4.0)]
    scn = _scene((6.0, 6.0), people, [])
    ctx = DynamicContext.from_problem(scn)
    known = _known(scn)
    way = escape_path(ctx, 0.0, (6.0, 6.0), known)
    t1 = way[1, 0]
    rest = _still_clear(ctx, way, t1, way[1, 1:], known)
    assert rest is not None and np.allclose(rest, way[1:])
    _check_way(scn, ctx, way, (6.0, 6.0))
    # the robot is not on it: nothing to keep to
    assert _still_clear(ctx, way, t1, way[1, 1:] + 0.5, known) is None
    # someone turns and walks along the rest of the way: it is dropped
    mid = len(way) // 2
    q = way[mid, 1:]  # where the way is at its middle instant
    walker = known[0].__class__(index=9, t=t1, q=q - np.array([1.0, 0.0]) * (way[mid, 0] - t1),
                                v=np.array([1.0, 0.0]), shape=known[0].shape)
    assert _still_clear(ctx, way, t1, way[1, 1:], [*known, walker]) is None


def test_in_a_crowd_the_last_resort_is_the_fan_alone():
    from gwac.online.escape import ESCAPE_MAX_NEAR, _escape
    from gwac.online.route import Route

    def people(k):
        return [((6.0 + 3.0 * np.cos(a), 6.0 + 3.0 * np.sin(a)), (0.0, 0.0))
                for a in np.arange(k) * 2 * np.pi / k]

    route = Route(np.array([[6.0, 6.0], [11.5, 11.5]]))
    for k, searched in ((ESCAPE_MAX_NEAR, True), (ESCAPE_MAX_NEAR + 1, False)):
        scn = _scene((6.0, 6.0), people(k), [])
        ctx = DynamicContext.from_problem(scn)
        d = _escape(ctx, 0.0, route, _known(scn), 0)
        assert (d is not None) is searched
        # without the gate (the crowd steering's evade) it searches among any number
        d = _escape(ctx, 0.0, route, _known(scn), 0, gate=False)
        assert d is not None and d.kind.value == "evade"


def test_quarter_period_steps_find_the_narrow_way_that_period_steps_miss():
    # a bar across the world comes up at the robot (5 m/s top speed, 0.1 s period); its
    # only way out is up through a 0.4 m wide corridor between the margins of two people
    # standing side by side. Period steps need 0.25 m more than the margin between their
    # checks, and no cell centre of theirs has it on both sides; quarter periods need a
    # quarter of that
    sq = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
    pos = (5.0, 5.0)
    scn = scenario_from_dict({
        "version": 1, "world": [0, 0, 10, 10], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": list(pos), "goal": [5.0, 9.5], "speed": 1.0, "max_speed": 5.0,
                  "sensor_range": 30.0},
        "dynamic_obstacles": [
            {"shape": [[-6, -0.1], [6, -0.1], [6, 0.1], [-6, 0.1]], "start": [5.0, 4.2],
             "legs": [{"velocity": [0.0, 1.0], "duration": 60.0}]},
            {"shape": sq, "start": [4.3, 6.0], "legs": [{"velocity": [0, 0], "duration": 60}]},
            {"shape": sq, "start": [5.7, 6.0], "legs": [{"velocity": [0, 0], "duration": 60}]}],
        "planner": {"method": "exact", "dynamic": {"sensing_period": 0.1}},
    })
    ctx = DynamicContext.from_problem(scn)
    assert escape_path(ctx, 0.0, pos, _known(scn)) is None
    way = escape_path(ctx, 0.0, pos, _known(scn), substeps=4)
    assert way is not None and way[-1, 2] > 6.5  # through the corridor, past the people
    _check_way(scn, ctx, way, pos, 4)
    # and W/A C's last resort takes it (the first two searches fail, no way is kept)
    from gwac.online.escape import _escape
    from gwac.online.route import Route

    d = _escape(ctx, 0.0, Route([pos, (5.0, 9.5)]), _known(scn), 0)
    assert d is not None and d.kind == "evade"
    _check_way(scn, ctx, ctx._escape_way, pos, 4)  # the quarter-period way it drives
    assert ctx._escape_way[-1, 2] > 6.5


def _reach_reference(first, free, steps, w, j0, j1, i0, i1, stencils, which, centres,
                     r=None):
    """The search's reachable sets the plain way (scipy's binary dilation of each set within
    its window by the disk of radius ``r`` cells, ``w`` by default, the free mask, the
    stencils cleared within the window), as gwac 0.9.2 computed them."""
    from scipy import ndimage

    def clear_stencils(reach, j0, j1, i0, i1, stencils, which, cj, ci):
        m = stencils.shape[1] // 2
        for p in range(len(which)):
            mask = np.zeros_like(reach)
            a0, b0 = cj[p] - m, ci[p] - m
            sa = slice(max(a0, j0), min(a0 + 2 * m + 1, j1))
            sb = slice(max(b0, i0), min(b0 + 2 * m + 1, i1))
            if sa.start < sa.stop and sb.start < sb.stop:
                mask[sa, sb] = stencils[which[p]][sa.start - a0:sa.stop - a0,
                                                  sb.start - b0:sb.stop - b0]
            reach &= ~mask

    offs = np.arange(-w, w + 1)
    disk = np.hypot(*np.meshgrid(offs, offs)) <= (w if r is None else r) * (1 + 1e-12)
    size = first.shape[0]
    first = first.copy()  # the first step's set is cleared too
    cj, ci = centres(1)
    clear_stencils(first, j0, j1, i0, i1, stencils, which, cj, ci)
    if not first.any():
        return [], 0
    sets = [first]
    for k in range(2, steps + 1):
        j0, j1 = max(0, j0 - w), min(size, j1 + w)
        i0, i1 = max(0, i0 - w), min(size, i1 + w)
        reach = np.zeros_like(first)
        reach[j0:j1, i0:i1] = ndimage.binary_dilation(sets[-1][j0:j1, i0:i1], structure=disk)
        reach &= free
        cj, ci = centres(k)
        clear_stencils(reach, j0, j1, i0, i1, stencils, which, cj, ci)
        if not reach.any():
            return sets, k - 1
        sets.append(reach)
    return sets, steps


@settings(max_examples=80, deadline=None)
@given(st.integers(20, 150), st.integers(1, 3), st.integers(2, 12), st.floats(0.0, 0.4),
       st.integers(0, 6), st.integers(0, 2**32 - 1), st.booleans())
def test_the_compiled_reachable_sets_are_the_plain_dilation_cell_for_cell(size, w, steps,
                                                                         density, people,
                                                                         seed, knight):
    # knight: moves within sqrt(w**2 + 1) cells, as the fine grid's (2, 1) for w = 2
    from gwac.online._kernels import reach_sets
    from gwac.online.escape import _pack, _unpack

    rng = np.random.default_rng(seed)
    free = rng.random((size, size)) >= density
    c = size // 2
    j0, j1 = max(0, c - w), min(size, c + w + 1)
    first = np.zeros((size, size), dtype=bool)
    first[j0:j1, j0:j1] = rng.random((j1 - j0, j1 - j0)) < 0.7
    first[c, c] = True
    m = int(rng.integers(1, 12))
    stencils = rng.random((2, 2 * m + 1, 2 * m + 1)) < 0.6
    which = rng.integers(0, 2, size=people).astype(np.int64)
    t0, dt, cell = 0.3, 0.1, float(rng.uniform(0.02, 0.5))
    x00, y00 = rng.uniform(-20.0, 20.0, 2)  # the grid's first centre
    Q0 = np.column_stack([x00, y00]) + rng.uniform(-5.0, size + 5.0, size=(people, 2)) * cell
    Vo = rng.uniform(-3.0, 3.0, size=(people, 2))

    def centres(k):
        Q = Q0 + Vo * ((t0 + k * dt) - t0)
        return (np.rint((Q[:, 1] - y00) / cell).astype(np.int64),
                np.rint((Q[:, 0] - x00) / cell).astype(np.int64))

    r = float(np.hypot(w, 1)) if knight else float(w)
    ref, n_ref = _reach_reference(first, free, steps, w, j0, j1, j0, j1, stencils, which,
                                  centres, r)
    offs = np.arange(-w, w + 1)
    disk = np.hypot(*np.meshgrid(offs, offs)) <= r * (1 + 1e-12)
    reach_of = np.array([np.max(np.flatnonzero(r)) - w if r.any() else -1 for r in disk])
    lower = np.arange(size)[None, :] < np.arange(size + 1)[:, None]
    sets, n = reach_sets(_pack(first), _pack(free), _pack(lower), steps, w, reach_of,
                         j0, j1, j0, j1, _pack(stencils), which, Q0, Vo, t0, dt, x00, y00,
                         cell)
    assert n == n_ref
    for s in range(n):
        np.testing.assert_array_equal(_unpack(sets[s], size), ref[s])


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.05, 1.0))
def test_the_obstacles_left_out_of_the_exact_check_keep_more_than_it_asks(seed, keep):
    from gwac.online.escape import _hull, _move_gaps, _within

    rng = np.random.default_rng(seed)
    known = [Sensed(index=i, t=float(rng.uniform(-0.5, 0.0)), q=rng.uniform(-4, 4, 2),
                    v=rng.uniform(-2, 2, 2), shape=np.asarray(HEXAGON) * rng.uniform(0.3, 2))
             for i in range(12)]
    t = np.sort(rng.uniform(0.0, 2.0, 6))
    way = np.column_stack([t, np.cumsum(rng.uniform(-0.3, 0.3, (6, 2)), axis=0)])
    A, B = way[:-1], way[1:]
    kept = {b.index for b in _within(known, A, B, keep)}
    for b in known:
        gaps = _move_gaps(b, _hull(b.shape), A[:, 1:], A[:, 0], B[:, 1:], B[:, 0])
        if b.index not in kept:  # left out: far enough by the exact test too
            assert gaps.min() > keep


def test_the_exact_check_leaves_out_only_the_far_obstacles():
    from gwac.online.escape import _within

    way = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 2.0, 0.0]])
    square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    near = Sensed(0, 0.0, np.array([2.0, 0.9]), np.zeros(2), square)   # 0.4 m off the way
    coming = Sensed(1, 0.0, np.array([1.0, 5.0]), np.array([0.0, -4.0]), square)  # crosses it
    far = Sensed(2, 0.0, np.array([1.0, 5.0]), np.zeros(2), square)
    kept = _within([near, coming, far], way[:-1], way[1:], keep=0.5)
    assert [b.index for b in kept] == [0, 1]


@settings(max_examples=80, deadline=None)
@given(st.integers(5, 140), st.integers(2, 10), st.floats(0.05, 0.9), st.integers(0, 2**32 - 1),
       st.sampled_from([2.0, float(np.sqrt(5.0))]))
def test_the_compiled_trace_back_takes_the_cells_the_plain_one_took(size, steps, density,
                                                                    seed, r):
    from gwac.online._kernels import trace_cells
    from gwac.online.escape import _pack

    rng = np.random.default_rng(seed)
    sets = rng.random((steps, size, size)) < density
    cur = (int(rng.integers(0, size)), int(rng.integers(0, size)))
    sets[-1][cur] = True
    for s in range(steps - 1):  # one cell at least in every window the plain loop reads
        sets[s][min(size - 1, cur[0] + 2), cur[1]] |= s % 3 == 0
    w = 2  # (r: 2 cells a step, or the fine grid's sqrt(5))
    plain, c = [], cur
    for s in range(steps - 2, -1, -1):  # gwac 0.9.2's loop
        a0, b0 = max(0, c[0] - w), max(0, c[1] - w)
        pj, pi = np.nonzero(sets[s][a0:c[0] + w + 1, b0:c[1] + w + 1])
        if not len(pj):
            return  # (the search never asks for a step without a cell in reach)
        pj, pi = pj + a0, pi + b0
        d = np.hypot(pj - c[0], pi - c[1])
        best = int(np.argmin(np.where(d <= r * (1 + 1e-12), d, np.inf)))
        c = (int(pj[best]), int(pi[best]))
        plain.append(c)
    got = trace_cells(_pack(sets), cur[0], cur[1], w, r)
    assert [tuple(map(int, x)) for x in got] == plain


def _diagonal_bar(half: float):
    """The direction (1, 1) / sqrt(2) and a bar 0.2 m wide, ``2 * half`` long, across it."""
    u, n = np.array([1.0, 1.0]) / np.sqrt(2), np.array([1.0, -1.0]) / np.sqrt(2)
    return u, [list(c * half * n + d * 0.1 * u) for c, d in ((1, -1), (1, 1), (-1, 1), (-1, -1))]


@pytest.mark.parametrize("gap, v", [(0.3, 1.8), (0.6, 1.8), (0.4, 1.7), (0.6, 1.9)])
def test_the_fine_grid_outruns_along_a_diagonal_what_the_default_grid_cannot(gap, v):
    # a 12 m bar sweeps at the robot along the diagonal at 1.7-1.9 m/s (top speed 2): on
    # the default grid the robot makes 0.71 of its top speed along the diagonal and is
    # caught within 2 s; the fine grid's makes 0.95 there (alternating (2, 1) and (1, 2))
    u, bar = _diagonal_bar(6.0)
    pos = (6.0, 6.0)
    q = np.array(pos) - u * (0.3 + 0.1 + gap)
    scn = _scene(pos, [(tuple(q), tuple(v * u))], [], margin=0.3, shape=bar,
                 world=(0, 0, 20, 20), goal=(19.0, 19.0))
    ctx = DynamicContext.from_problem(scn)
    assert escape_path(ctx, 0.0, pos, _known(scn), substeps=4) is None
    way = escape_path(ctx, 0.0, pos, _known(scn), substeps=4, grid=ESCAPE_FINE_GRID)
    assert way is not None
    _check_way(scn, ctx, way, pos, 4)
    assert np.dot(way[-1, 1:] - pos, u) > 3.0  # away along the diagonal
    with pytest.raises(ValueError, match="grid: must be at least 2"):
        escape_path(ctx, 0.0, pos, _known(scn), grid=1.5)


def test_only_the_crowd_steerings_last_resort_searches_the_fine_grid():
    from gwac.online.escape import _escape
    from gwac.online.route import Route

    # the bar of the test above, 6 m long: short enough for stencils that fit the grids of
    # quarter periods (a 12 m one gets no quarter-period search from _escape)
    u, bar = _diagonal_bar(3.0)
    pos = (6.0, 6.0)
    scn = _scene(pos, [(tuple(np.array(pos) - u * 0.9), tuple(1.8 * u))], [], margin=0.3,
                 shape=bar, world=(0, 0, 20, 20), goal=(19.0, 19.0))
    ctx = DynamicContext.from_problem(scn)
    route = Route([pos, (19.0, 19.0)])
    assert _escape(ctx, 0.0, route, _known(scn), 0) is None  # W/A C's: the fan next
    d = _escape(ctx, 0.0, route, _known(scn), 0, gate=False, fine_grid=True)
    assert d is not None and d.kind == "evade"
    _check_way(scn, ctx, ctx._escape_way, pos, 4)


def test_the_crowd_steering_and_wac_ask_for_the_fine_grid(monkeypatch):
    # the bar of the test above, now faster than the robot: no velocity is free, the
    # steering evades and its way out runs all four searches (none finds a way); W/A C's
    # last resort, on the same scene without crowd steering, runs the four too (0.12.1),
    # and three without LAST_RESORT_FINE_GRID
    import importlib

    import gwac.online.escape as escape
    from gwac.online.decide import decide
    from gwac.online.route import Route
    from gwac.online.strategy import GwacStrategy

    u, bar = _diagonal_bar(3.0)
    pos = (6.0, 6.0)
    scn = _scene(pos, [(tuple(np.array(pos) - u * 0.9), tuple(2.2 * u))], [], margin=0.3,
                 shape=bar, world=(0, 0, 20, 20), goal=(19.0, 19.0))
    grids = []
    search = escape.escape_path

    def spy(*args, grid=2.0, **kwargs):
        grids.append(grid)
        return search(*args, grid=grid, **kwargs)

    monkeypatch.setattr(escape, "escape_path", spy)
    ctx = DynamicContext.from_problem(scn)
    d = GwacStrategy(ctx, crowd=1).decide(0.0, Route([pos, (19.0, 19.0)]), _known(scn))
    assert d.kind == "evade" and grids.count(ESCAPE_FINE_GRID) == 1 and len(grids) == 4
    grids.clear()
    ctx = DynamicContext.from_problem(scn)
    decide(ctx, 0.0, Route([pos, (19.0, 19.0)]), _known(scn))
    assert grids.count(ESCAPE_FINE_GRID) == 1 and len(grids) == 4
    grids.clear()
    decide_module = importlib.import_module("gwac.online.decide")  # (the module, not the
    monkeypatch.setattr(decide_module, "LAST_RESORT_FINE_GRID", False)  # function)
    ctx = DynamicContext.from_problem(scn)
    decide(ctx, 0.0, Route([pos, (19.0, 19.0)]), _known(scn))
    assert len(grids) == 3 and ESCAPE_FINE_GRID not in grids


def test_a_fine_grid_way_keeps_out_of_a_sharp_static_corner():
    # a thin wedge (a 10 degree tip) enlarged by a small margin, the robot just off its tip
    # and a person coming from the open side: a move between two centres free of the wedge
    # must not cut across the tip on either grid
    a = np.radians(5.0)
    tip = np.array([8.0, 6.0])
    wedge = [tip.tolist(), (tip + 4 * np.array([-np.cos(a), np.sin(a)])).tolist(),
             (tip + 4 * np.array([-np.cos(a), -np.sin(a)])).tolist()]
    for grid in (2.0, ESCAPE_FINE_GRID):
        for y in (5.9, 6.0, 6.1):
            pos = (8.4, y)
            scn = _scene(pos, [((11.0, y), (-1.5, 0.0))], [wedge], margin=0.05,
                         shape=[[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
            ctx = DynamicContext.from_problem(scn)
            for sub in (1, 4):
                way = escape_path(ctx, 0.0, pos, _known(scn), target=(4.0, y), substeps=sub,
                                  grid=grid)
                assert way is not None
                _check_way(scn, ctx, way, pos, sub)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.05, 1.0))
def test_the_first_step_keeps_the_cells_the_per_obstacle_check_keeps(seed, keep):
    # the first step measures all the close obstacles in one call; each cell must come out
    # as the plain loop over the obstacles, one exact check each (_move_gaps), has it
    from gwac.online.escape import _first_step, _hull, _move_gaps

    rng = np.random.default_rng(seed)
    scn = _scene((6.0, 6.0), [], [])
    ctx = DynamicContext.from_problem(scn)
    pos = np.array([6.0, 6.0]) + rng.uniform(-0.05, 0.05, 2)
    known = [Sensed(index=i, t=float(rng.uniform(-0.5, 0.0)), q=pos + rng.uniform(-2.5, 2.5, 2),
                    v=rng.uniform(-2, 2, 2), shape=np.asarray(HEXAGON) * rng.uniform(0.3, 2))
             for i in range(int(rng.integers(0, 9)))]
    hulls = [_hull(b.shape) for b in known]
    ax = np.arange(-4, 5) * 0.1
    X, Y = np.meshgrid(pos[0] + ax, pos[1] + ax)
    reach = rng.random(X.shape) < 0.7
    t0 = 0.0
    got = _first_step(ctx, reach, X, Y, pos, t0, t0 + 0.1, known, hulls, keep)
    want = reach.copy()
    js, iis = np.nonzero(reach)
    C = np.column_stack([X[js, iis], Y[js, iis]])
    for b, h in zip(known, hulls, strict=True):
        ok = _move_gaps(b, h, pos, t0, C, t0 + 0.1) >= keep
        want[js[~ok], iis[~ok]] = False
    np.testing.assert_array_equal(got, want)


def test_the_shape_caches_answer_by_value_whichever_array_asks():
    from gwac.online.escape import _hull, _hull_and_radius, _stencil

    a = np.asarray(HEXAGON, dtype=float)
    b = a.copy()  # the same shape in another array
    c = a * 2.0
    ha, ra = _hull_and_radius(a)
    hb, rb = _hull_and_radius(b)
    assert np.array_equal(hb, ha) and rb == ra
    assert _hull_and_radius(a) is _hull_and_radius(a)  # asked again: the cached answer
    assert _hull_and_radius(c)[1] == pytest.approx(2.0 * ra)
    assert _hull_and_radius(HEXAGON)[1] == ra  # a list, not an array: by value
    assert np.array_equal(_stencil(a, 0.5, 0.1), _stencil(b, 0.5, 0.1))
    assert _stencil(c, 0.5, 0.1).shape[0] > _stencil(a, 0.5, 0.1).shape[0]
    # the same array with another need or cell: another stencil, each the one computed anew
    from gwac.online.escape import _stencil_of

    for need, cell in [(0.5, 0.1), (0.9, 0.1), (0.5, 0.2), (0.9, 0.2)]:
        np.testing.assert_array_equal(_stencil(a, need, cell),
                                      _stencil_of(_hull(a.copy()), need, cell))
    assert _stencil(a, 0.9, 0.1).shape != _stencil(a, 0.5, 0.1).shape
    assert _stencil(a, 0.5, 0.2).shape != _stencil(a, 0.5, 0.1).shape

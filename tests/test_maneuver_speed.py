"""The shortcuts of gwac.online.maneuver give the results of the plain computations.

- ``_local_dijkstra`` with a ``_FixedPairs`` (segment tests shared by the shapes of one
  maneuver, and by the maneuvers of one decision) and its graph pruned by a lower bound
  gives the detour of the graph of all nodes, testing every pair against all polygons;
- a decision with the per-decision caches (standing obstacles, shared segment tests, the
  detours that failed) is the decision without them;
- ``_keep_clear`` measuring only the pairs that can be nearer than ``margin`` takes the move
  (and reports the clearance) of measuring all of them;
- ``_evade`` skipping candidates that cannot beat the best so far takes the candidate of
  scoring them all;
- the compiled Dijkstra of the local graphs gives scipy's distances, along shortest paths.
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from gwac.geometry import convex_hull
from gwac.geometry.polygons import obstacles_containing
from gwac.online import DynamicContext, Route, Sensed
from gwac.online import maneuver as man
from gwac.online._kernels import shortest_from_first
from gwac.online.decide import decide
from gwac.online.forbidden import _in_slack_ring, forbidden_map
from gwac.scenario import scenario_from_dict


def _hexagon(r=0.25):
    R = r / math.cos(math.pi / 6)
    a = np.arange(6) * (math.pi / 3)
    return np.column_stack([R * np.cos(a), R * np.sin(a)])


def _ctx(statics=()):
    scn = scenario_from_dict({
        "version": 1, "world": [0, 0, 15, 15], "margin": 0.3, "enlarge": "offset",
        "robot": {"start": [0.3, 7.0], "goal": [14.7, 8.0], "speed": 1.0, "max_speed": 2.0,
                  "sensor_range": 6.0},
        "static_obstacles": [list(map(list, p)) for p in statics],
    })
    return DynamicContext.from_problem(scn)


BOX = [[6.0, 2.0], [7.0, 2.0], [7.0, 3.5], [6.0, 3.5]]


def _holds(p, poly, tol):
    """Whether ``poly`` holds ``p`` (strictly, farther than ``tol`` inside)."""
    return bool(obstacles_containing(p, [poly], tol))


def _crowd(rng, n, moving):
    """``n`` sensed hexagons around the middle, some moving."""
    out = []
    for k in range(n):
        q = rng.uniform([3.0, 4.0], [12.0, 11.0])
        v = rng.uniform(-1.5, 1.5, 2) if rng.random() < moving else np.zeros(2)
        out.append(Sensed(k, 0.0, q, v, _hexagon()))
    return out


def _swept(hull, rng):
    """An obstacle's shapes as :func:`gwac.online.maneuver._maneuver` makes them."""
    here = np.array([rng.uniform(3.5, 6.0), rng.uniform(5.0, 10.0)])
    v = rng.uniform(-1.5, 1.5, 2)
    return [hull + here] + [convex_hull(np.vstack([hull + here, hull + here + v * h]))
                            for h in (2.0, 5.0, 10.0)]


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 40), st.booleans())
def test_shared_pair_tests_and_pruned_graphs_give_the_same_detours(seed, n_others, static):
    rng = np.random.default_rng(seed)
    ctx = _ctx([BOX] if static else ())
    pos = np.array([rng.uniform(1.0, 3.0), rng.uniform(5.0, 10.0)])
    route = Route([pos, [7.5, rng.uniform(6.0, 9.0)], [14.7, 8.0]])
    hull = convex_hull(_hexagon(0.25 + 0.3 + 0.1))
    others = [hull + rng.uniform([2.0, 2.0], [13.0, 13.0]) for _ in range(n_others)]
    others = [p for p in others if not _holds(pos, p, ctx.tol)]
    radius = 2.0 * 0.7 + 4.0 * ctx.margin + 20.0
    fm = type("FM", (), {"scratch": {}})()  # what _FixedPairs.of keeps its tests on
    # obstacles to go round one after the other, as in one decision: two moving ones (the
    # same others), then one of those standing (the others without it)
    rounds = [(_swept(hull, rng), others), (_swept(hull, rng), others)]
    if others:
        rounds.append(([others[0]], others[1:]))
    for shapes, rest in rounds:
        pairs = man._FixedPairs.of(ctx, pos, route, rest, shapes, radius, fm)
        for shape in shapes:
            if _holds(pos, shape, ctx.tol):
                continue
            args = (ctx, pos, route, [shape, *rest], radius, *ctx.world)
            got = man._local_dijkstra(*args, pairs)
            ref = man._local_dijkstra(*args, prune=False)
            assert (got is None) == (ref is None)
            if ref is not None:
                assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
    if not static:  # the same others, route and (no) static nodes: the tests are shared
        shapes = rounds[0][0]
        first = man._FixedPairs.of(ctx, pos, route, others, shapes, radius, fm)
        assert man._FixedPairs.of(ctx, pos, route, others, shapes, radius, fm) is first
        if others:  # but not with other others (the same static nodes: none)
            assert man._FixedPairs.of(ctx, pos, route, others[1:], shapes, radius, fm) \
                is not first


def _same_decision(a, b):
    assert a.kind == b.kind and a.speed == b.speed and a.until == b.until
    assert np.array_equal(a.knots, b.knots)
    assert np.array_equal(a.route.points, b.route.points)
    assert a.events == b.events


def _decide_without_caches(ctx, t0, route, known, monkeypatch):
    """:func:`gwac.online.decide.decide` with the caches that one decision keeps on its
    forbidden map emptied before every use (each :func:`_maneuver` works as if it were the
    first)."""
    standing, of = man._standing, man._FixedPairs.of.__func__

    def fresh_standing(ctx, t0, pos, known, fm):  # (each _maneuver asks for it first)
        fm.scratch.pop("standing", None)
        fm.scratch.pop("failed", None)
        return standing(ctx, t0, pos, known, fm)

    def fresh_of(cls, ctx, pos, route, others, shapes, radius, fm):
        fm.scratch.pop("pairs", None)
        return of(cls, ctx, pos, route, others, shapes, radius, fm)

    with monkeypatch.context() as m:
        m.setattr(man, "_standing", fresh_standing)
        m.setattr(man._FixedPairs, "of", classmethod(fresh_of))
        return decide(ctx, t0, route, known)


def test_the_caches_of_one_decision_change_nothing(monkeypatch):
    # crowds round the robot, a third standing still: W/A C maneuvers (several obstacles
    # to go round in one decision) and evades; each decision is the one without the caches
    kinds = []
    for seed in range(200):
        rng = np.random.default_rng(seed)
        ctx = _ctx([BOX] if seed % 2 else ())
        pos = rng.uniform([5.0, 6.0], [8.0, 9.0])
        route = Route([pos, [10.0, rng.uniform(4.0, 11.0)], [14.7, 8.0]])
        known = _crowd(rng, int(rng.integers(10, 40)), float(rng.choice([0.33, 0.67])))
        known = [b for b in known if not _holds(pos, b.shape + b.q, ctx.tol)]
        got = decide(ctx, 0.0, route, known)
        ref = _decide_without_caches(ctx, 0.0, route, known, monkeypatch)
        _same_decision(got, ref)
        kinds.append(got.kind.name)
    # the cases the caches are for came up
    n_man = kinds.count("MANEUVER")
    assert n_man >= 25 and n_man + kinds.count("EVADE") >= 50, kinds


def test_shapes_grouped_by_size_give_shapelys_polygons_and_radii():
    import shapely

    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    shapes = [_hexagon(0.3), np.array(BOX) - 6.0, _hexagon(0.2), tri]
    polys = man._shapely_polygons(shapes)
    assert all(p.equals_exact(shapely.Polygon(s), 0.0) for p, s in zip(polys, shapes, strict=True))
    assert np.array_equal(man._radii(shapes), [np.max(np.hypot(*s.T)) for s in shapes])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 60))
def test_keep_clear_measures_what_matters(seed, n):
    rng = np.random.default_rng(seed)
    ctx = _ctx()
    pos = rng.uniform([4.0, 5.0], [11.0, 10.0])
    route = Route([pos, [14.7, 8.0]])
    known = _crowd(rng, n, 0.7)
    got = man._keep_clear(ctx, 0.0, route, known, 0)
    # every pair measured: a lower bound of -inf sends all of them to shapely
    orig = man._origin_dist
    man._origin_dist = lambda p, q: np.full(p.shape[:-1], -np.inf)
    try:
        ref = man._keep_clear(ctx, 0.0, route, known, 0)
    finally:
        man._origin_dist = orig
    _same_decision(got, ref)


def _evade_reference(ctx, t0, route, known):
    """The chosen step aside of scoring every candidate (None when none is acceptable)."""
    pos = route.points[0]
    cand = man._evade_candidates(ctx, pos)
    plain = _in_slack_ring(ctx, pos, known, t0)
    nxt = route.points[1] if len(route.points) > 1 else pos
    best = None
    for e in cand:
        if not man.segments_free(pos[None], e[None], ctx.static_packed, ctx.tol)[0]:
            continue
        back = man.segments_free(e[None], nxt[None], ctx.static_packed, ctx.tol)[0]
        r = Route([pos, e, *route.points[1:]] if back else [pos, e, *route.points])
        d = float(np.hypot(*(e - pos)))
        t_arr = t0 + d / ctx.max_speed
        far = t_arr + 10.0
        th, _, kh = forbidden_map(ctx, r, known, t0, plain).first_hit(
            np.array([[0.0, t0], [d, t_arr], [d, far]]))
        if kh >= 0 and th <= t_arr + ctx.look(man.STEP_ASIDE_SAFE_S):  # no time to get away
            continue
        score = (min(th, far) - t_arr) - 0.01 * d
        if best is None or score > best[0]:
            best = (score, e)
    return None if best is None else best[1]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 60), st.booleans())
def test_evade_takes_the_best_candidate(seed, n, static):
    # routes of 2-4 points, the next vertex sometimes on a step-aside place or within a
    # millimetre of one (where the candidates' maps are cut short: _EVADE_REACH)
    rng = np.random.default_rng(seed)
    ctx = _ctx([BOX] if static else ())
    pos = rng.uniform([4.0, 1.5], [11.0, 10.0])
    pts = [pos, *rng.uniform(1.0, 14.0, (int(rng.integers(0, 3)), 2)), [14.7, 8.0]]
    if rng.random() < 0.5:
        place = man._evade_candidates(ctx, pos)[int(rng.integers(0, 16))]
        pts.insert(1, place + rng.choice([0.0, 1e-4, 9e-4, 1.1e-3]) * rng.normal(size=2))
    route = Route(pts)
    known = _crowd(rng, n, 0.7)
    got = man._evade(ctx, 0.0, route, known, 0)
    ref = _evade_reference(ctx, 0.0, route, known)
    assert (got is None) == (ref is None)
    if ref is not None:
        assert np.array_equal(got.route.points[1], ref)


def test_keep_clear_keeps_more_than_the_bare_margin_when_it_can():
    # a person standing just beside the straight way on: driving on keeps exactly the margin
    # (0.3 m), which the next period's news can take away; a move that keeps the margin plus
    # a period of closing speed exists (and still makes way), and is taken
    ctx = _ctx()
    pos = np.array([5.0, 7.0])
    ob = Sensed(0, 0.0, np.array([6.0, 7.55]), np.zeros(2), _hexagon())  # bottom side y = 7.3
    d = man._keep_clear(ctx, 0.0, Route([pos, [14.7, 7.0]]), [ob], 0)
    cap = ctx.margin + ctx.period * (ctx.max_speed + 0.0)
    (ev,) = d.events
    assert ev["kind"] == "evade" and ev["clearance"] >= cap - 1e-9
    assert math.dist(d.route.points[1], [14.7, 7.0]) < math.dist(pos, [14.7, 7.0])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40))
def test_a_step_aside_goes_where_there_is_time_to_get_away(seed, n):
    # the place _evade steps to stays safe (the forbidden map of its route) for at least
    # max(1 s, 10 periods) after the robot gets there
    rng = np.random.default_rng(seed)
    ctx = _ctx()
    pos = rng.uniform([4.0, 1.5], [11.0, 10.0])
    route = Route([pos, [14.7, 8.0]])
    known = _crowd(rng, n, 0.7)
    d = man._evade(ctx, 0.0, route, known, 0)
    if d is None:
        return
    e = d.route.points[1]
    dist = float(np.hypot(*(e - pos)))
    t_arr = dist / ctx.max_speed
    look = ctx.look(man.STEP_ASIDE_SAFE_S)
    fm = forbidden_map(ctx, d.route, known, 0.0, _in_slack_ring(ctx, pos, known, 0.0))
    th, _, kh = fm.first_hit(np.array([[0.0, 0.0], [dist, t_arr], [dist, t_arr + look]]))
    assert kh < 0, (th, t_arr)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), density=st.floats(0.0, 1.0),
       ties=st.booleans())
def test_local_graph_shortest_paths_are_scipys(seed, n, density, ties):
    # edges of a random graph, each once (lower end first, as the local graph gives them);
    # with ties, lengths from a few values, so that shortest paths tie
    rng = np.random.default_rng(seed)
    ii, jj = np.triu_indices(n, 1)
    keep = rng.random(len(ii)) < density
    ii, jj = ii[keep], jj[keep]
    w = rng.integers(1, 4, len(ii)).astype(float) if ties else rng.uniform(1e-12, 5.0, len(ii))
    dist, pred = shortest_from_first(n, ii, jj, w)
    want = dijkstra(csr_matrix((w, (ii, jj)), shape=(n, n)), directed=False, indices=0)
    assert np.array_equal(dist, want)
    # every predecessor is one step of a shortest path (scipy may pick another on a tie)
    length = {(a, b): x for a, b, x in zip(ii, jj, w, strict=True)}
    assert pred[0] == -9999
    for v in range(1, n):
        if np.isinf(dist[v]):
            assert pred[v] == -9999
        else:
            u = int(pred[v])
            assert dist[u] + length[min(u, v), max(u, v)] == dist[v]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 40), st.integers(1, 12))
def test_first_hits_are_those_of_the_forbidden_maps(seed, n, n_routes):
    # many routes at once (some of one point, some with repeated points), each with a
    # schedule of going on and standing: the answers of one map per route
    from gwac.online.forbidden import first_hits

    rng = np.random.default_rng(seed)
    ctx = _ctx()
    known = _crowd(rng, n, 0.7)
    pos = rng.uniform([4.0, 4.0], [11.0, 11.0])
    plain = _in_slack_ring(ctx, pos, known, 0.0)
    routes, plans = [], []
    for _ in range(n_routes):
        pts = [pos, *rng.uniform(1.0, 14.0, (int(rng.integers(0, 4)), 2))]
        if len(pts) > 1 and rng.random() < 0.3:
            pts.insert(1, pts[1])  # a repeated point, which Route drops
        r = Route(pts)
        s = np.sort(rng.uniform(0.0, r.length, 3))
        t = np.cumsum(rng.uniform(0.0, 3.0, 3))
        routes.append(r)
        plans.append(np.column_stack([s, t]))
    got = first_hits(ctx, [r.segments() for r in routes], plans, known, 0.0, plain)
    ref = [forbidden_map(ctx, r, known, 0.0, plain).first_hit(k)
           for r, k in zip(routes, plans, strict=True)]
    assert np.array_equal(np.array(got), np.array(ref), equal_nan=True)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 4), st.sampled_from([0.0, 1e-4, 1e-3, 1.0]))
def test_head_segments_are_the_routes(seed, n_rest, near):
    # places anywhere, some within `near` of the route's next point, some at the robot
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 10.0, 2)
    ends, rests = [], []
    for _ in range(8):
        rest = rng.uniform(0.0, 10.0, (n_rest, 2))
        e = rng.uniform(0.0, 10.0, 2)
        if n_rest and rng.random() < 0.5:
            e = rest[0] + rng.uniform(-near, near, 2)
        if rng.random() < 0.1:
            e = pos.copy()
        ends.append(e)
        rests.append(rest)
    got = man._head_segments(pos, np.array(ends), rests, man._EVADE_REACH)
    for g, e, rest in zip(got, ends, rests, strict=True):
        ref = Route(man._head(pos, e, rest, man._EVADE_REACH)).segments()
        assert all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(g, ref, strict=True))


def test_standing_obstacles_that_hold_the_robot_are_not_walls_of_its_detours():
    # two people standing still: one 0.5 m from the robot, whose forbidden shape (enlarged
    # by the margin) holds it, one far off. Only the far one becomes an obstacle of the
    # local graphs (a robot inside a wall has no way out)
    ctx = _ctx()
    pos = np.array([7.0, 7.0])
    near = Sensed(0, 0.0, pos + [0.5, 0.0], np.zeros(2), _hexagon())
    far = Sensed(1, 0.0, np.array([11.0, 11.0]), np.zeros(2), _hexagon())
    mover = Sensed(2, 0.0, np.array([3.0, 7.0]), np.array([1.0, 0.0]), _hexagon())
    known = [near, far, mover]
    fm = forbidden_map(ctx, Route([pos, [14.7, 8.0]]), known, 0.0,
                       _in_slack_ring(ctx, pos, known, 0.0))
    assert man._holding(pos, [fm.hull(0) + near.q], ctx.tol)[0]  # the near one holds it
    assert [k for k, *_ in man._standing(ctx, 0.0, pos, known, fm)] == [1]

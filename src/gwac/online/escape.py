"""A way out in space and time, sought when no W/A C action is safe (before the fixed fan of
:func:`gwac.online.maneuver._keep_clear`).

The fan tries straight moves only: a hop (1 s of motion, then standing) or a flight, each
static-free for as long as it moves. Some ways out are not straight: in a pocket between a
wall and a row of obstacles walking past, the robot gets out by running to the wall and
sliding along it while they pass (env1 seed 1692 of the 10 000-run experiment). This module
searches such ways on a grid in space and time, against the same constant-velocity
prediction, and is *conservative*: a way it returns keeps the margin from every sensed
obstacle's predicted shape (its convex hull) and stays clear of the enlarged static obstacles
and in the world for the whole search (:data:`ESCAPE_HORIZON`, rounded up to whole steps,
and at least two sensing periods).

* Time runs in steps ``dt`` of one sensing period, or a fraction of one (``substeps``; at
  most :data:`MAX_STEPS` steps). The grid's
  cell is half a step (``max_speed * dt / 2``); in each step the robot moves straight from a
  cell centre to one of its 8 neighbours or to the centre two cells away along an axis (at
  most ``max_speed``; the first step, from where it really is, to any centre within a step).
  Along the diagonals that robot makes only 0.71 of the top speed. With ``grid=sqrt(5)``
  (:data:`ESCAPE_FINE_GRID`) the cell is a step over the square root of 5 and the moves
  also go to the centres (2, 1) cells away: at least 0.89 of the top speed in every
  direction.
* A cell centre counts as free at a step when its distance to every predicted hull is at
  least ``margin + tol + (max_speed + v) * dt / 2`` (``v`` the fastest sensed speed): the
  distance between the robot and an obstacle changes by at most ``max_speed + v`` per second,
  so a straight step between two such centres keeps ``margin + tol`` throughout. The cells
  are cleared with a stencil per shape (the cells within that distance of the hull, grown by
  half a cell's diagonal for where the reference point lies in its cell; the distance
  rounded up to an eighth of a cell, so that stencils can be shared). This check ends every
  step, the first one too, so that both ends of every step are checked. The first step is
  checked exactly (the relative motion against each hull, shapely distances), to within half
  the audit's tolerance: W/A C's plans may leave the robot on a margin's very edge.
* Static obstacles: a centre counts as free when it is at least half a step plus ``tol``
  from every enlarged static polygon (then a straight step between two free centres stays
  out of them), and in the world.

The reachable sets are made in one compiled kernel (:func:`gwac.online._kernels.reach_sets`;
the first step's exact test before it) on rows of bits, 64 cells a word: each step's set is
the last one's grown by a move (row by row, each row widened by up to two cells), the free
mask and the stencils cleared; the way
back is traced in another (:func:`gwac.online._kernels.trace_cells`). The exact first step
and the tests of the obstacles' distances skip the obstacles that a bound shows to be
farther than the margin.

Of the cells still reachable at the horizon the search heads for one deepest inside them
(the farthest from being caught), the nearest of those to the route's next vertex, and traces
the way back to the robot; the robot drives its first sensing period and decides again.
:func:`_escape` searches twice: first keeping one sensing period of closing speed of spare
clearance beyond the margin (:data:`ESCAPE_SPARE`: predictions are a period old when they
change), then the bare margin. When both fail it keeps to the rest of the last way found,
if the robot is on it and it still keeps the margin from the current predictions (a search
from a place on that way can fail where the way does not: its horizon reaches further).
Without that, it searches a third time with the bare margin in quarter periods
(:data:`ESCAPE_FINE_SUBSTEPS`; not when its stencils would be wider than its grid, as for a
slow robot among long obstacles): the allowance for what happens between two checks shrinks
with the step (at 5 m/s and a 0.1 s period, from 0.25 m plus the obstacles' share to a
quarter of that), and narrower ways count. The crowd steering's evade (``fine_grid``)
searches a fourth time when that fails too: the same steps, on the grid of
:data:`ESCAPE_FINE_GRID`; so does W/A C's last resort since 0.12.1
(:data:`gwac.online.decide.LAST_RESORT_FINE_GRID`). In a crowd scene W/A C may keep to the
rest of a way the steering found, checked again as any kept way is.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import ndimage

from ..geometry.convex import convex_hull, distance_to_convex
from ..geometry.predicates import segments_free
from ._kernels import reach_sets, trace_cells
from .context import DynamicContext
from .decision import Decision, _pt
from .kinds import DecisionKind, EventKind
from .route import Route, Sensed, motion_arrays

__all__ = ["ESCAPE_FINE_GRID", "ESCAPE_FINE_SUBSTEPS", "ESCAPE_HORIZON", "ESCAPE_MAX_NEAR",
           "ESCAPE_SPARE", "escape_path"]

#: seconds a way out found by :func:`escape_path` keeps the margin for
ESCAPE_HORIZON = 2.0
#: most steps of a search (its grid is then ``4 * MAX_STEPS + 3`` cells across; with
#: a sensing period shorter than ``ESCAPE_HORIZON / MAX_STEPS`` the horizon is shorter)
MAX_STEPS = 80
#: sensing periods of closing speed (``period * (max_speed + the fastest sensed speed)``) of
#: clearance beyond the margin that the first search keeps; without such a way, the second
#: keeps the bare margin
ESCAPE_SPARE = 1.0
#: most obstacles within the search's reach for :func:`_escape` to search (the paper's scenes
#: have at most 8 moving obstacles); in a denser crowd the last resort is the fan alone: the
#: search's cost grows with the obstacles near it, and crowds are for the steering
#: (``planner.dynamic.crowd``)
ESCAPE_MAX_NEAR = 12
#: time steps per sensing period of the third search, run when the first two and the last
#: way fail (fewer when :data:`MAX_STEPS` would otherwise cut its horizon: 2 or 3 for periods
#: of 0.05-0.099 s; none below 0.05 s, or when its stencils would be wider than its grid)
ESCAPE_FINE_SUBSTEPS = 4
#: cells per step of the fourth search of the crowd steering's evade, run when the third
#: fails (:func:`_escape` with ``fine_grid``): cells of a step over the square root of 5,
#: moves to the centres within sqrt(5) cells, (2, 1) included, so that the searched robot
#: makes at least 0.89 of its top speed in every direction (0.71 along the diagonals on
#: the grid of the other searches, 2 cells a step, but all of it along the axes, where the
#: fine grid's makes 0.89: so it runs after the others, not instead of them)
ESCAPE_FINE_GRID = math.sqrt(5.0)

_HULLS: dict = {}
_HULLS_BY_ID: dict = {}
_STENCILS: dict = {}
_STENCILS_BY_ID: dict = {}
_GEOMS: dict = {}


def _statics(ctx: DynamicContext) -> list[np.ndarray]:
    packed = ctx.static_packed
    return [packed.V[packed.off[i]:packed.off[i + 1]] for i in range(packed.count)]


def escape_path(ctx: DynamicContext, t0: float, pos, known: list[Sensed],
                horizon: float = ESCAPE_HORIZON, target=None,
                extra: float = 0.0, substeps: int = 1, grid: float = 2.0) -> np.ndarray | None:
    """A way that keeps the margin of every predicted obstacle for ``horizon`` seconds.

    Parameters
    ----------
    ctx : DynamicContext
        The run's context (world, enlarged static obstacles, margin, ``max_speed``,
        sensing period).
    t0 : float
        Current time, s.
    pos : array_like, shape (2,)
        The robot's position.
    known : list of Sensed
        The sensed obstacles (constant-velocity predictions from ``t0``).
    horizon : float, optional
        Seconds (default :data:`ESCAPE_HORIZON`; rounded up to whole steps, and at least two
        sensing periods, the one the robot drives and the next).
    target : array_like, shape (2,), optional
        Of the cells deepest inside those still reachable at the horizon (the farthest from
        being caught), the way to the one nearest this point (default ``pos``) is returned.
    extra : float, optional
        Metres of clearance to keep beyond the margin (default 0; the margin's role above is
        then played by ``margin + extra``).
    substeps : int, optional
        Time steps per sensing period (default 1): ``dt`` above is ``period / substeps``.
    grid : float, optional
        Cells per step (default 2: cells of half a step, moves to the 8 neighbours and 2
        cells along the axes; :data:`ESCAPE_FINE_GRID` adds the (2, 1) moves). The moves
        go to the centres within ``grid`` cells; at least 2, less than 3.

    Returns
    -------
    numpy.ndarray, shape (k + 1, 3), or None
        Rows ``[t, x, y]`` every step ``dt`` from ``(t0, pos)`` to ``t0 + horizon``
        rounded up to whole steps (at most :data:`MAX_STEPS` of them; straight moves
        between the rows, each at most ``max_speed`` fast), or None when the
        search finds no way (or the robot is already within ``margin + extra - tol / 2`` of an
        obstacle, from where it certifies none).

    Examples
    --------
    In the fig5 scene, a robot 3 m from a 1 m square that comes at it at 1 m/s gets out of
    its way:

    >>> from gwac.scenario import load_scenario
    >>> from gwac.online.route import Sensed
    >>> ctx = DynamicContext.from_problem(load_scenario("fig5"))
    >>> square = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    >>> ob = Sensed(index=0, t=0.0, q=np.array([8.0, 5.0]), v=np.array([-1.0, 0.0]),
    ...             shape=square)
    >>> way = escape_path(ctx, 0.0, [5.0, 5.0], [ob])
    >>> way[0].tolist(), bool(np.isclose(way[-1, 0], 2.0))
    ([0.0, 5.0, 5.0], True)
    """
    if not 2.0 <= grid < 3.0:
        raise ValueError(f"grid: must be at least 2 and less than 3, got {grid}")
    pos = np.asarray(pos, dtype=float)
    dt = ctx.period / substeps
    steps = max(2 * substeps, int(math.ceil(horizon / dt - 1e-9)))
    vmax = ctx.max_speed
    step = vmax * dt
    if not step > 0.0:
        return None
    vp = max((b.speed for b in known), default=0.0)
    margin, tol = ctx.margin, ctx.tol
    need = _need(ctx, vp, dt, extra)
    steps = min(steps, MAX_STEPS)  # (a shorter horizon for very short periods)
    cell = step / grid  # moves: to the centres within ``grid`` cells
    q0 = _predicted(known, t0)
    rad = np.array([_radius(b.shape) for b in known])
    d0 = np.hypot(*(q0 - pos).T)
    near = np.flatnonzero(d0 <= rad + need + (vmax + vp) * steps * dt + cell)
    obs = [known[k] for k in near]
    hulls = [_hull(b.shape) for b in obs]
    Q0 = q0[near]
    keep = margin + extra - 0.5 * tol  # what the first step keeps (see the module)
    # (only an obstacle whose circumcircle comes within keep + tol can hold the robot)
    for k in np.flatnonzero(d0[near] < rad[near] + keep + tol):
        if distance_to_convex(pos[None, :], hulls[k] + Q0[k])[0] < keep:
            return None  # within a margin already: no certain way out from here
    r_cells = grid  # step / cell
    w = int(math.floor(r_cells))
    n = w * steps + 1  # a move changes each coordinate by at most w cells
    ax = np.arange(-n, n + 1) * cell
    X, Y = np.meshgrid(pos[0] + ax, pos[1] + ax)      # [iy, ix]
    x0, y0, x1, y1 = ctx.world
    free = (X >= x0 + tol) & (X <= x1 - tol) & (Y >= y0 + tol) & (Y <= y1 - tol)
    pad = 0.5 * step + tol
    for poly in _statics(ctx):
        lo, hi = poly.min(axis=0) - pad, poly.max(axis=0) + pad
        if hi[0] < X[0, 0] or lo[0] > X[0, -1] or hi[1] < Y[0, 0] or lo[1] > Y[-1, 0]:
            continue
        win = free & (X >= lo[0]) & (X <= hi[0]) & (Y >= lo[1]) & (Y <= hi[1])
        if win.any():
            import shapely

            sel = np.flatnonzero(win)
            shp = shapely.Polygon(poly)
            d = shapely.distance(shapely.points(X.ravel()[sel], Y.ravel()[sel]), shp)
            free.ravel()[sel[d < pad]] = False
    # the stencils' need rounded up to 1/8 cell (more room kept, never less), so that they
    # can be cached: people share a few shapes
    need_q = math.ceil(need / (0.125 * cell)) * 0.125 * cell
    stack, which = _stencil_stack([_stencil(b.shape, need_q, cell) for b in obs])
    Vo = np.array([b.v for b in obs], dtype=float).reshape(-1, 2)
    offs = np.arange(-w, w + 1)
    disk = np.hypot(*np.meshgrid(offs, offs)) <= r_cells * (1 + 1e-12)

    # the first step, from the robot's real place to the centres within one step, exactly
    j0 = i0 = n - w  # the window that holds all that is reachable (it grows by w a step)
    j1 = i1 = n + w + 1
    reach = np.zeros_like(free)  # (nothing beyond the window is within a step)
    win = (slice(j0, j1), slice(i0, i1))
    reach[win] = (np.hypot(X[win] - pos[0], Y[win] - pos[1]) <= step * (1 + 1e-12)) & free[win]
    reach = _first_step(ctx, reach, X, Y, pos, t0, t0 + dt, obs, hulls, keep)
    # then, compiled, on rows of bits (64 cells a word): each step's set the free cells
    # within a move of the last one's (the first step's: those above), less the cells within
    # ``need`` of a hull at the step's end (the obstacles' stencils), so that a step that
    # ends there, and the next one that starts there, keep the margin. A move: dj rows, up
    # to reach_of[dj + w] columns either way (the disk's)
    reach_of = np.array([np.max(np.flatnonzero(row)) - w if row.any() else -1
                         for row in disk], dtype=np.int64)
    size = X.shape[0]
    sets, done = reach_sets(_pack(reach), _pack(free), _columns_below(size), steps, w, reach_of,
                            j0, j1, i0, i1, _pack(stack), which, np.ascontiguousarray(Q0), Vo,
                            t0, dt, X[0, 0], Y[0, 0], cell)
    if done < steps:
        return None
    return _trace(sets, size, X, Y, pos, t0, dt, r_cells, pos if target is None else target)


def _need(ctx: DynamicContext, v_ob: float, dt: float, extra: float = 0.0) -> float:
    """The distance a free cell centre keeps from every predicted hull in steps of ``dt``
    (see the module): the margin (plus ``extra``) and ``tol``, and half a step of the
    closing speed (``max_speed`` plus ``v_ob``, the fastest sensed speed)."""
    return ctx.margin + extra + ctx.tol + 0.5 * (ctx.max_speed + v_ob) * dt


def _pack(cells: np.ndarray) -> np.ndarray:
    """Boolean cells (..., n) as rows of 64-bit words (..., ceil(n / 64)): bit ``b % 64`` of
    word ``b // 64`` is cell b."""
    n = cells.shape[-1]
    nw = (n + 63) // 64
    pad = np.zeros((*cells.shape[:-1], 64 * nw), dtype=bool)
    pad[..., :n] = cells
    return np.ascontiguousarray(
        np.packbits(pad, axis=-1, bitorder="little").view("<u8").astype(np.uint64))


@functools.lru_cache(maxsize=16)
def _columns_below(size: int) -> np.ndarray:
    """Row c of the result: the columns below c of a grid ``size`` wide, packed."""
    return _pack(np.arange(size)[None, :] < np.arange(size + 1)[:, None])


def _unpack(rows: np.ndarray, size: int) -> np.ndarray:
    """Packed rows (..., words) back as boolean cells (..., ``size``)."""
    cells = np.unpackbits(rows.astype("<u8").view(np.uint8), axis=-1, bitorder="little")
    return cells[..., :size].astype(bool)


def _geom(hull: np.ndarray):
    """The shapely geometry of a hull (a point or a segment when it has no area); made
    once per hull array (the hulls are cached, :func:`_hull_and_radius`)."""
    return _by_identity(_GEOMS, hull, (), _geom_of)


def _geom_of(hull: np.ndarray):
    import shapely

    if len(hull) >= 3:
        return shapely.Polygon(hull)
    return shapely.LineString(hull) if len(hull) == 2 else shapely.Point(hull[0])


def _stencil_stack(stencils: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The distinct stencils padded to one (odd) size, and each obstacle's index in it."""
    ids: dict[int, int] = {}
    uniq: list[np.ndarray] = []
    which = np.empty(len(stencils), dtype=np.int64)
    for p, st in enumerate(stencils):
        k = ids.get(id(st))
        if k is None:
            k = ids[id(st)] = len(uniq)
            uniq.append(st)
        which[p] = k
    size = max((st.shape[0] for st in uniq), default=1)
    stack = np.zeros((max(1, len(uniq)), size, size), dtype=np.bool_)
    for k, st in enumerate(uniq):
        o = (size - st.shape[0]) // 2
        stack[k, o:o + st.shape[0], o:o + st.shape[1]] = st
    return stack, which


def _hull_and_radius(shape) -> tuple[np.ndarray, float]:
    """The convex hull of a shape and its largest distance from the reference point. Cached:
    people share a few shapes (by value), and a shape array is asked for again and again
    (by identity, the cheaper look-up, checked against the array itself: shape arrays, the
    scene's, are not changed in place)."""
    return _by_identity(_HULLS_BY_ID, shape, (), _hull_by_value)


def _hull_by_value(shape) -> tuple[np.ndarray, float]:
    arr = np.ascontiguousarray(shape, dtype=float)
    key = arr.tobytes()
    got = _HULLS.get(key)
    if got is None:
        if len(_HULLS) > 4096:
            _HULLS.clear()
        h = convex_hull(arr)
        got = _HULLS[key] = (h, float(np.max(np.hypot(*h.T))))
    return got


def _by_identity(cache: dict, obj, args: tuple, make):
    """``make(obj, *args)``, cached under ``(id(obj), *args)`` while ``obj`` is the array
    asked for (the entry keeps it, so that its id stays its own; other objects are not
    cached this way)."""
    key = (id(obj), *args)
    got = cache.get(key)
    if got is not None and got[0] is obj:
        return got[1]
    value = make(obj, *args)
    if isinstance(obj, np.ndarray):
        if len(cache) > 4096:
            cache.clear()
        cache[key] = (obj, value)
    return value


def _hull(shape) -> np.ndarray:
    return _hull_and_radius(shape)[0]


def _radius(shape) -> float:
    """The largest distance of the shape from its reference point (that of its hull)."""
    return _hull_and_radius(shape)[1]


def _stencil(shape, need: float, cell: float) -> np.ndarray:
    """The cells to clear around an obstacle whose reference point is at the centre cell:
    those within ``need`` of its hull, for any place of the reference point in that cell (its
    distance to the centre is at most half a diagonal, which the stencil adds). Cached."""
    return _by_identity(_STENCILS_BY_ID, shape, (need, cell), _stencil_by_value)


def _stencil_by_value(shape, need: float, cell: float) -> np.ndarray:
    arr = np.ascontiguousarray(shape, dtype=float)
    key = (arr.tobytes(), need, cell)
    st = _STENCILS.get(key)
    if st is None:
        if len(_STENCILS) > 4096:
            _STENCILS.clear()
        st = _STENCILS[key] = _stencil_of(_hull(arr), need, cell)
    return st


def _stencil_of(hull: np.ndarray, need: float, cell: float) -> np.ndarray:
    h = cell * math.sqrt(0.5)
    r = float(np.max(np.hypot(*hull.T))) + need + h  # (the hull's radius)
    m = int(math.ceil(r / cell))
    g = np.arange(-m, m + 1) * cell
    GX, GY = np.meshgrid(g, g)
    P = np.column_stack([GX.ravel(), GY.ravel()])
    return (distance_to_convex(P, hull) < need + h).reshape(GX.shape)


def _move_gaps(b: Sensed, hull: np.ndarray, A, ta, B, tb) -> np.ndarray:
    """Distances from ``b``'s predicted hull of the straight moves from ``A`` (at ``ta``) to
    ``B`` (at ``tb``), row by row (``A`` or ``ta`` may be one for all): against a straight
    constant-velocity motion the relative move is straight too."""
    import shapely

    qa = b.q + b.v * (np.asarray(ta, dtype=float).reshape(-1, 1) - b.t)
    qb = b.q + b.v * (np.asarray(tb, dtype=float).reshape(-1, 1) - b.t)
    ra, rb = np.broadcast_arrays(np.asarray(A, float) - qa, np.asarray(B, float) - qb)
    return shapely.distance(shapely.linestrings(np.stack([ra, rb], axis=1)), _geom(hull))


def _predicted(known: list[Sensed], t: float) -> np.ndarray:
    """(n, 2): each obstacle's predicted reference point at ``t``, ``q + v * (t - t_b)``
    (the arithmetic of :meth:`Sensed.position`, for all at once)."""
    q, v, ts = motion_arrays(known)
    return q + v * (t - ts)[:, None]


def _first_step(ctx, reach, X, Y, pos, t0, t1, obs, hulls, keep) -> np.ndarray:
    """The cells of ``reach`` that the straight move from ``pos`` (at ``t0``) to their centre
    (at ``t1``) reaches keeping ``keep`` from every obstacle, and clear of the statics."""
    import shapely

    js, iis = np.nonzero(reach)
    if not len(js):
        return reach
    C = np.column_stack([X[js, iis], Y[js, iis]])
    ok = np.ones(len(C), dtype=bool)
    # an obstacle farther than keep from the robot's reach in this step (its hull's radius,
    # the robot's move to the farthest centre and its own move added) keeps every gap
    # >= keep: only the others are measured (with a micrometre to spare over rounding)
    move = float(np.max(np.hypot(*(C - pos).T)))
    if obs:
        q, v, ts = motion_arrays(obs)
        qa = q + v * (t0 - ts)[:, None]                         # predicted at t0
        rad = np.array([_radius(b.shape) for b in obs])
        sp = np.array([b.speed for b in obs])
        far = np.hypot(*(qa - pos).T) - rad - move - sp * (t1 - t0)
        close = np.flatnonzero(~(far > keep + 1e-6))  # (a NaN is measured, as it was)
        if len(close):
            # all the close obstacles' relative moves in one call (against a straight
            # constant-velocity motion the relative move is straight too)
            qb = q[close] + v[close] * (t1 - ts[close])[:, None]
            ra = np.broadcast_to((pos - qa[close])[:, None, :], (len(close), len(C), 2))
            rb = C[None, :, :] - qb[:, None, :]                  # (m, nC, 2)
            lines = shapely.linestrings(np.stack([ra, rb], axis=2).reshape(-1, 2, 2))
            geoms = np.repeat(np.array([_geom(hulls[k]) for k in close], dtype=object),
                              len(C))
            gaps = shapely.distance(lines, geoms).reshape(len(close), len(C))
            ok &= np.all(gaps >= keep, axis=0)
    if ctx.static_packed.count:
        sel = np.flatnonzero(ok)
        ok[sel] = segments_free(np.repeat(pos[None, :], len(sel), axis=0), C[sel],
                                ctx.static_packed, ctx.tol)
    out = np.zeros_like(reach)
    out[js[ok], iis[ok]] = True
    return out


def _trace(sets: np.ndarray, size: int, X, Y, pos, t0, dt, r_cells, target) -> np.ndarray:
    """The way from ``pos`` to the cell reachable at the horizon nearest ``target``, traced
    back through the reachable sets of the steps (packed, :func:`reach_sets`; each
    predecessor the nearest in reach)."""
    # the depth of the cells reachable at the horizon: their distance to the nearest other
    # cell, computed over their bounding box grown by one cell (which holds a nearest one
    # of each: clamp any other cell's coordinates to the grown box's). scipy does not count
    # the cells beyond the grid's edge, so a set that touches it gets the whole grid's
    last = _unpack(sets[-1], size)
    rows, cols = np.flatnonzero(last.any(axis=1)), np.flatnonzero(last.any(axis=0))
    if min(rows[0], cols[0]) == 0 or max(rows[-1], cols[-1]) == size - 1:
        a0 = b0 = 0
        depth = ndimage.distance_transform_edt(last)
    else:
        a0, b0 = rows[0] - 1, cols[0] - 1
        box = np.zeros((rows[-1] - a0 + 2, cols[-1] - b0 + 2), dtype=bool)
        box[1:-1, 1:-1] = last[a0 + 1:rows[-1] + 1, b0 + 1:cols[-1] + 1]
        depth = ndimage.distance_transform_edt(box)
    js, iis = np.nonzero(depth >= depth.max() - 1e-9)
    js, iis = js + a0, iis + b0
    end = np.column_stack([X[js, iis], Y[js, iis]])
    k = int(np.argmin(np.hypot(*(end - np.asarray(target, float)).T)))
    cur = (int(js[k]), int(iis[k]))
    rows = [[t0 + len(sets) * dt, X[cur], Y[cur]]]
    back = trace_cells(sets, cur[0], cur[1], int(math.floor(r_cells)), float(r_cells))
    for k, (j, i) in enumerate(back):
        rows.append([t0 + (len(sets) - 1 - k) * dt, X[j, i], Y[j, i]])
    rows.append([t0, float(pos[0]), float(pos[1])])
    return np.array(rows[::-1], dtype=float)


def _still_clear(ctx: DynamicContext, way, t0: float, pos, known: list[Sensed]):
    """The rest of the last way out, from ``(t0, pos)`` on, when the robot is on it, at least
    a sensing period of it is left, and it still keeps the margin from every sensed
    obstacle's current prediction (checked exactly, piece by piece); else None.

    A new search from a place on the last way can fail where the last way does not: its
    horizon reaches further. Keeping to the last way then buys the time it has left."""
    if way is None or not (way[0, 0] < t0 <= way[-1, 0] - ctx.period + 1e-9):
        return None
    at = np.array([np.interp(t0, way[:, 0], way[:, 1]), np.interp(t0, way[:, 0], way[:, 2])])
    if math.dist(at, pos) > 10.0 * ctx.tol:
        return None
    rest = np.vstack([[t0, pos[0], pos[1]], way[way[:, 0] > t0 + 1e-6]])
    A, B = rest[:-1], rest[1:]
    keep = ctx.margin - 0.5 * ctx.tol
    for b in _within(known, A, B, keep):
        if np.any(_move_gaps(b, _hull(b.shape), A[:, 1:], A[:, 0], B[:, 1:], B[:, 0]) < keep):
            return None
    if ctx.static_packed.count and not np.all(segments_free(
            rest[:-1, 1:], rest[1:, 1:], ctx.static_packed, ctx.tol)):
        return None
    return rest


def _within(known: list[Sensed], A: np.ndarray, B: np.ndarray, keep: float) -> list[Sensed]:
    """The obstacles of ``known`` that may come within ``keep`` of the robot on the straight
    pieces from ``A`` to ``B`` (rows ``[t, x, y]``): the others keep more than that from
    every piece, by a bound (the distance of the piece relative to the reference point, less
    the hull's radius) with a micrometre to spare over rounding."""
    if not known:
        return []
    q, v, ts = motion_arrays(known)
    q, v, ts = q[:, None, :], v[:, None, :], ts[:, None, None]       # (n, 1, 2), (n, 1, 1)
    ra = A[None, :, 1:] - (q + v * (A[None, :, :1] - ts))             # (n, pieces, 2)
    rb = B[None, :, 1:] - (q + v * (B[None, :, :1] - ts))
    d = rb - ra
    dd = np.einsum("npk,npk->np", d, d)
    u = np.clip(-np.einsum("npk,npk->np", ra, d) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    gap = np.hypot(*np.moveaxis(ra + u[..., None] * d, -1, 0)).min(axis=1)
    rad = np.array([_radius(b.shape) for b in known])
    return [b for b, g, r in zip(known, gap, rad, strict=True) if g - r <= keep + 1e-6]


def _stencils_fit(ctx: DynamicContext, known: list[Sensed], substeps: int,
                  grid: float = 2.0) -> bool:
    """Whether a search in ``substeps`` steps per period (``grid`` cells a step) has
    stencils no wider than ``4 * MAX_STEPS + 5`` cells (about the size of a grid of
    :data:`MAX_STEPS` steps): a slow robot's cells are small, and a long obstacle's stencil
    in them would cost more memory and time than a decision may."""
    cell = ctx.max_speed * ctx.period / substeps / grid
    v_ob = max((b.speed for b in known), default=0.0)
    need = _need(ctx, v_ob, ctx.period / substeps)
    widest = max((_radius(b.shape) for b in known), default=0.0) + need
    return cell > 0.0 and 2.0 * widest / cell <= 4 * MAX_STEPS + 5


def _escape(ctx: DynamicContext, t0: float, route: Route, known: list[Sensed],
            j: int | None, gate: bool = True, fine_grid: bool = False) -> Decision | None:
    """The ``evade`` decision that drives the first sensing period of a way out (towards the
    route's next vertex; see the module), or None when there is none.

    Its event's ``clearance`` is what the way keeps: the margin, plus the spare when the
    first search found it. With ``gate``, more than :data:`ESCAPE_MAX_NEAR` obstacles
    within the search's reach give no search (None: the fan); without it, the search runs
    among any number (the crowd steering's evade, :class:`gwac.online.strategy.GwacStrategy`).
    With ``fine_grid``, a fourth search (the third's steps, quarter periods or fewer, on the
    grid of :data:`ESCAPE_FINE_GRID`) follows when the third finds nothing.
    """
    pos = route.points[0]
    nxt = route.points[1] if len(route.points) > 1 else pos
    v_ob = max((b.speed for b in known), default=0.0)
    if gate and len(known) > ESCAPE_MAX_NEAR:
        reach = ctx.margin + (ctx.max_speed + v_ob) * ESCAPE_HORIZON + ctx.period * ctx.max_speed
        q = _predicted(known, t0)
        rad = np.array([_radius(b.shape) for b in known])
        if np.count_nonzero(np.hypot(*(q - pos).T) <= reach + rad) > ESCAPE_MAX_NEAR:
            return None  # a crowd: the fan (the search's cost grows with the people near)
    spare = ESCAPE_SPARE * ctx.period * (ctx.max_speed + v_ob)
    way = escape_path(ctx, t0, pos, known, target=nxt, extra=spare) if spare > 0 else None
    if way is None:
        spare = 0.0
        way = escape_path(ctx, t0, pos, known, target=nxt)
        if way is None:
            way = _still_clear(ctx, ctx._escape_way, t0, pos, known)
        # finer steps: a smaller Lipschitz allowance between the checks, finer cells
        sub = min(ESCAPE_FINE_SUBSTEPS, int(MAX_STEPS * ctx.period / ESCAPE_HORIZON + 1e-9))
        if way is None and sub >= 2 and _stencils_fit(ctx, known, sub):
            way = escape_path(ctx, t0, pos, known, target=nxt, substeps=sub)
            if way is None and fine_grid and \
                    _stencils_fit(ctx, known, sub, ESCAPE_FINE_GRID):
                way = escape_path(ctx, t0, pos, known, target=nxt, substeps=sub,
                                  grid=ESCAPE_FINE_GRID)
    ctx._escape_way = way
    if way is None:
        return None
    # drive the way itself over the period (a kept way's corners may fall inside it)
    t1 = t0 + ctx.period
    e = np.array([np.interp(t1, way[:, 0], way[:, 1]), np.interp(t1, way[:, 0], way[:, 2])])
    inner = way[(way[:, 0] > t0 + 1e-9) & (way[:, 0] < t1 - 1e-9)]
    pts, knots = [pos], [[0.0, t0]]
    for t, p in [*((r[0], r[1:]) for r in inner), (t1, e)]:
        ds = float(np.hypot(*(p - pts[-1])))
        if ds > 0.0:
            pts.append(np.asarray(p, dtype=float))
        knots.append([knots[-1][0] + ds, float(t)])
    knots = np.array(knots)
    ev = {"kind": EventKind.EVADE, "obstacle": j, "clearance": float(ctx.margin + spare)}
    if len(pts) == 1:
        ev["at"] = _pt(pos)
        return Decision(DecisionKind.EVADE, route, knots, obstacle=j, speed=0.0, until=t1,
                        events=[ev], standing=True, wait_at=pos)
    back = bool(segments_free(e[None, :], nxt[None, :], ctx.static_packed, ctx.tol)[0]) \
        if ctx.static_packed.count else True
    r = Route([*pts, *route.points[1:]] if back else [*pts, *route.points])
    sp = float(np.max(np.diff(knots[:, 0]) / np.diff(knots[:, 1])))
    ev.update({"from": _pt(pos), "to": _pt(e), "speed": sp})
    return Decision(DecisionKind.EVADE, r, knots, obstacle=j, speed=sp, until=t1,
                    events=[ev])

"""A second prediction of the sensed people, for the crowd steering.

The robot predicts every sensed obstacle by its last sensed velocity, kept (:class:`Sensed`).
Pedestrians' recorded positions jitter: the velocity of one 0.4 s leg is the person's
walking velocity only on average, so for a person walking with jitter the velocity kept
predicts worse than the person's mean velocity over the last second or so, while for one
who turns or stops it predicts better. :class:`SecondPrediction` tells the two kinds
apart by what each prediction would have said: at every new sensing of a person it scores
both predictions made ``lead`` seconds before (the velocity then kept, and the mean velocity
over the ``window`` seconds before then) against where the person is now. For the people whose
mean velocity has predicted better (squared errors summed, each earlier one weighed
``decay`` times less per sensing, at least two scored), it gives a second :class:`Sensed`
of the same person: the same place and sensing time, its mean velocity over the
``window`` seconds before that sensing. The ``gwac`` strategy's steering keeps clear of both
predictions (:data:`gwac.online.strategy.STEER_SECOND`). A person sensed standing (velocity
zero: a stop is sensed, not guessed), or one whose mean velocity is zero (just starting off
after a stop), gets none: the second prediction would be a walker where someone stands, or
a person standing where someone walks off, and the steering treats people standing still as
such (it replans round them when they block its way).

A second prediction is made at a sensing and kept while that sensing is the person's last
(a person walking straight on is not sensed anew); one of a person out of view is kept like
its first prediction, and is not forgotten when its own predicted place comes into view
empty.

The positions of the past come from the robot's own sensings: between two sensings of a
person, where the robot predicted it (its sensed velocity kept), so nothing outside what the
robot sensed is used.

Examples
--------
A person walking along x at 1 m/s whose recorded positions jitter by 3 cm across its way
(sensed every 0.4 s, at each recorded position): its mean velocity predicts better, and
the second prediction is the mean, close to (1, 0). One turning steadily by 0.3 rad every
0.4 s, without jitter, gets none: the velocity kept predicts better.

>>> import numpy as np
>>> sq = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
>>> rng = np.random.default_rng(0)
>>> p = np.column_stack([0.4 * np.arange(16), rng.normal(0.0, 0.03, 16)])
>>> sp = SecondPrediction()
>>> for k in range(15):
...     second = sp.extra([Sensed(0, 0.4 * k, p[k], (p[k + 1] - p[k]) / 0.4, sq)])
>>> [np.round(s.v, 2).tolist() for s in second]
[[1.0, -0.03]]
>>> sp, q = SecondPrediction(), np.zeros(2)
>>> for k in range(15):
...     v = np.array([np.cos(0.3 * k), np.sin(0.3 * k)])
...     second = sp.extra([Sensed(0, 0.4 * k, q.copy(), v, sq)])
...     q = q + 0.4 * v
>>> second
[]
"""

from __future__ import annotations

import math

import numpy as np

from .route import Sensed

__all__ = ["SecondPrediction"]


def _position(ob: Sensed, s: float) -> tuple[float, float]:
    """``ob.position(s)`` in Python floats (the same arithmetic, faster for one point)."""
    dt = s - ob.t
    return float(ob.q[0] + ob.v[0] * dt), float(ob.q[1] + ob.v[1] * dt)


def _at(history: list[Sensed], s: float) -> Sensed | None:
    """The sensing in force at time ``s`` (the last one made at or before it), or None."""
    for ob in reversed(history):
        if ob.t <= s + 1e-9:
            return ob
    return None


class _Person:
    """One person's sensings (the last few seconds), the scores of both predictions, and
    the second prediction made for its last sensing."""

    __slots__ = ("history", "kept", "mean", "scored", "made_for", "made")

    def __init__(self):
        self.history: list[Sensed] = []
        self.kept = self.mean = 0.0  # decayed sums of squared errors
        self.scored = 0
        self.made_for: Sensed | None = None  # the sensing the second prediction was made for
        self.made: Sensed | None = None  # (None: that sensing gets none)


class SecondPrediction:
    """The second prediction of the sensed people (see :mod:`gwac.online.second`).

    Parameters
    ----------
    window : float, optional
        Seconds over which the mean velocity is taken (default 1.2).
    lead : float, optional
        Seconds ahead at which the two predictions are scored (default 1.2).
    decay : float, optional
        Weight of a score relative to the next one (default 0.7).
    min_dv : float, optional
        m/s: no second prediction when the mean velocity is within this of the sensed one
        (default 0.02).
    """

    def __init__(self, window: float = 1.2, lead: float = 1.2, decay: float = 0.7,
                 min_dv: float = 0.02):
        self.window = float(window)
        self.lead = float(lead)
        self.decay = float(decay)
        self.min_dv = float(min_dv)
        self.reset()

    def reset(self) -> None:
        """Forget everything (a new run)."""
        self._people: dict[int, _Person] = {}

    def _mean(self, history: list[Sensed], s: float,
              a: Sensed | None = None) -> tuple[float, float] | None:
        """The mean velocity over the ``window`` seconds before ``s``, or None (``a``: the
        sensing in force at ``s``, when known)."""
        a = _at(history, s) if a is None else a
        b = _at(history, s - self.window)
        if a is None or b is None:
            return None
        w = self.window
        ax, ay = _position(a, s)
        bx, by = _position(b, s - w)
        return (ax - bx) / w, (ay - by) / w

    def _record(self, p: _Person, ob: Sensed) -> None:
        """Add the sensing ``ob`` and score both predictions made ``lead`` seconds before it
        against it."""
        history = p.history
        history.append(ob)
        s = ob.t - self.lead
        before = history[:-1]
        past = _at(before, s)
        if past is None:
            return
        vm = self._mean(before, s, past)
        if vm is None:
            return
        kx, ky = _position(past, ob.t)
        px, py = _position(past, s)
        qx, qy = float(ob.q[0]), float(ob.q[1])
        mx, my = px + vm[0] * self.lead, py + vm[1] * self.lead
        e_kept = (kx - qx) ** 2 + (ky - qy) ** 2
        e_mean = (mx - qx) ** 2 + (my - qy) ** 2
        p.kept = self.decay * p.kept + e_kept
        p.mean = self.decay * p.mean + e_mean
        p.scored += 1
        # keep only what later scores and means can need
        cut = ob.t - self.lead - self.window - 1.0
        while len(history) > 1 and history[1].t <= cut:
            del history[0]

    def extra(self, known: list[Sensed]) -> list[Sensed]:
        """Record the new sensings in ``known``, and return the second predictions.

        Parameters
        ----------
        known : list of Sensed
            The sensed obstacles (call it at every decision, so that no sensing is missed).

        Returns
        -------
        list of Sensed
            One per person whose mean velocity has predicted better, with the index, place,
            sensing time and shape of its sensing and its mean velocity; the same objects
            while the sensing is.
        """
        out = []
        people = self._people
        for ob in known:
            p = people.get(ob.index)
            if p is None:
                p = people[ob.index] = _Person()
            if not p.history or p.history[-1] is not ob:
                self._record(p, ob)
            if p.scored < 2 or not p.mean < p.kept or ob.stopped:
                continue
            if p.made_for is not ob:  # (all that decides changes with a new sensing only)
                vm = self._mean(p.history, ob.t)
                p.made_for, p.made = ob, (
                    None if (vm is None or vm == (0.0, 0.0)
                             or math.hypot(vm[0] - ob.v[0], vm[1] - ob.v[1]) < self.min_dv)
                    else Sensed(ob.index, ob.t, ob.q, np.array(vm), ob.shape))
            if p.made is not None:
                out.append(p.made)
        return out

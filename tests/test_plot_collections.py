"""``plot_scene`` draws many obstacle pieces (an imported map) as one PolyCollection per kind:
the same picture as one patch per piece, pixel for pixel, with the same legend."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

import gwac.plotting.figures as figures
from gwac.maps import random_static_scene
from gwac.plotting import plot_scene


def _draw(scn):
    fig = Figure(figsize=(4, 4), dpi=80)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    artists = plot_scene(scn, ax=ax)
    fig.canvas.draw()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    return ax, artists, labels, np.asarray(fig.canvas.buffer_rgba()).copy()


@pytest.fixture(scope="module")
def scene():
    return random_static_scene(figures.COLLECTION_MIN + 20, seed=3, shapes="mixed")


def test_collections_above_the_threshold(scene, monkeypatch):
    ax, artists, labels, img = _draw(scene)
    colls = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(colls) == 2 and all(c in artists for c in colls)
    enl, raw = sorted(colls, key=lambda c: c.get_zorder())
    assert (enl.get_zorder(), raw.get_zorder()) == (1, 2)
    assert len(raw.get_paths()) == len(scene.static_obstacles)
    assert len(enl.get_paths()) >= len(scene.static_obstacles)
    assert tuple(raw.get_facecolor()[0]) == to_rgba(figures.STATIC)
    assert tuple(enl.get_facecolor()[0]) == to_rgba(figures.ENLARGED_FACE)
    assert tuple(enl.get_edgecolor()[0]) == to_rgba(figures.ENLARGED_EDGE)
    assert list(enl.get_linewidth()) == [1.0] and list(raw.get_linewidth()) == [0.8]
    assert not [p for p in ax.patches if p.get_zorder() in (1, 2)]  # no patch per piece
    monkeypatch.setattr(figures, "COLLECTION_MIN", 10**9)  # one patch per piece
    ax2, _, labels2, img2 = _draw(scene)
    assert not [c for c in ax2.collections if isinstance(c, PolyCollection)]
    assert len([p for p in ax2.patches if p.get_zorder() == 2]) == len(scene.static_obstacles)
    assert labels == labels2 and "static obstacle" in labels and "enlargement" in labels
    assert np.array_equal(img, img2)

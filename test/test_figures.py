"""trajectory.png reads: no two labels overlap (their drawn boxes, from matplotlib's renderer),
none leaves the axes or covers the legend, the flown track is drawn over the plans, and the
legend names every vessel's encounter (issue #21 item 5)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.text import Text

from usv_interfaces_py.scenario import load_scenario
from usv_tools.demo import plot_trajectory, trajectory_figure
from usv_tools.figures import LABEL_GID, _plt

ROOT = Path(__file__).resolve().parent.parent


def crowded_run(scenario):
    """A flown track through one meeting point where every vessel passes at the same moment
    and every judged event happens: every label wants the same place."""
    meet = np.array([5000.0, 5000.0])
    t = np.linspace(0.0, 2000.0, 401)
    sx, sy = scenario.start[:2]
    gx, gy = scenario.goal
    half = len(t) // 2
    xs = np.concatenate([np.linspace(sx, meet[0], half), np.linspace(meet[0], gx, len(t) - half)])
    ys = np.concatenate([np.linspace(sy, meet[1], half), np.linspace(meet[1], gy, len(t) - half)])
    flown = np.column_stack([t, xs, ys, np.zeros_like(t)])
    tracks = {}
    for vid, ang in zip(range(1, 7), np.linspace(0, 2 * np.pi, 6, endpoint=False)):
        vx, vy = 3.0 * np.cos(ang), 3.0 * np.sin(ang)
        tk = t[half]
        px = meet[0] + 40.0 * np.cos(ang) + vx * (t - tk)
        py = meet[1] + 40.0 * np.sin(ang) + vy * (t - tk)
        tracks[vid] = np.column_stack([t, px, py, np.full_like(t, vx), np.full_like(t, vy),
                                       np.full_like(t, 88.0), np.full_like(t, 13.0)])
    plans = [np.column_stack([t[::20], xs[::20] + 30 * k, ys[::20], np.zeros(len(t[::20])),
                              np.full(len(t[::20]), 5.0)]) for k in range(30)]
    events = [{'kind': kind, 'x': meet[0] + 5.0 * i, 'y': meet[1], 't_s': 1000.0 + i}
              for i, kind in enumerate(('collision', 'red_zone', 'margin', 'margin'))]
    colregs = [{'vessel': 1, 'kind': 'head_on', 'risk': True, 'violations': ['sts']},
               {'vessel': 2, 'kind': 'crossing_give_way', 'risk': True, 'violations': []},
               {'vessel': 3, 'kind': 'overtaking', 'risk': False, 'violations': []}]
    return flown, tracks, plans, events, colregs


@pytest.fixture(scope='module')
def figure():
    scenario = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    flown, tracks, plans, events, colregs = crowded_run(scenario)
    fig = trajectory_figure(scenario, flown, tracks, plans, events=events, colregs=colregs)
    yield fig, tracks
    _plt().close(fig)


def test_labels_never_overlap(figure):
    fig, tracks = figure
    ax = fig.axes[0]
    fig.canvas.draw()  # as savefig draws it
    renderer = fig.canvas.get_renderer()
    labels = [a for a in ax.texts if a.get_gid() == LABEL_GID]
    for a in labels:
        a.update_positions(renderer)
    # 6 start labels + 6 closest-approach labels + 4 events, 10 of them near one point:
    # every one placed
    assert len(labels) == 16, [a.get_text() for a in labels]
    boxes = [Text.get_window_extent(a, renderer) for a in labels]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not boxes[i].overlaps(boxes[j]), (labels[i].get_text(), labels[j].get_text())
    frame = ax.get_window_extent(renderer)
    legend = ax.get_legend().get_window_extent(renderer)
    for a, b in zip(labels, boxes):
        assert frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0 and b.y1 <= frame.y1, \
            a.get_text()
        assert not b.overlaps(legend), a.get_text()
    # the labels near the meeting point all wanted one place: the farthest moved got a
    # leader line back to their point
    moved = [a for a in labels if a.arrow_patch is not None]
    assert moved


def test_flown_track_over_plans_and_roles_in_legend(figure):
    fig, tracks = figure
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.lines}
    flown = lines['flown (CyberShip II)']
    plans = [ln for ln in ax.lines if ln.get_gid() == 'plan']
    assert len(plans) == 30
    assert plans and all(p.get_zorder() < flown.get_zorder() for p in plans)
    assert all(p.get_alpha() <= 0.25 and p.get_linewidth() < flown.get_linewidth()
               for p in plans)
    assert flown.get_path_effects(), 'the flown track has a casing that keeps it visible'
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert 'V1: head on: sts' in legend
    assert 'V2: crossing give way' in legend
    assert 'V3: overtaking, no risk' in legend
    assert 'V4: no encounter judged' in legend
    assert {'red zone (the domain)', 'blue zone', 'green zone'} <= set(legend)


def test_plot_trajectory_writes_png(tmp_path):
    scenario = load_scenario(ROOT / 'config' / 'workspace1.yaml')
    flown, tracks, plans, events, colregs = crowded_run(scenario)
    out = plot_trajectory(scenario, flown, tracks, plans, tmp_path / 'trajectory.png',
                          events=events, colregs=colregs)
    assert out.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'

"""Figures of the benchmark: paths like the paper's Fig. 7, and convergence curves.

Plotting lives here, never in the algorithms; matplotlib is imported lazily with the Agg
backend so that the core and the nodes never need a display.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from usv_interfaces_py.domain import domain_axes, domain_outline
from usv_planner.algorithms import LABELS
from usv_interfaces_py.scenario import Scenario

COLORS = {'aco': '#1f77b4', 'acols_out_teta': '#ff7f0e', 'acols_curve_path': '#2ca02c',
          'acols_oc': '#d62728', 'pso': '#9467bd'}
ZONE_STYLE = (('green', '#2ca02c'), ('blue', '#1f77b4'), ('red', '#d62728'))


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def domain_polygon(x, y, heading, axes, scale=1.0, n=72):
    """Outline (xs, ys) [m] of a zone of a ship domain with extents ``axes`` (fore, stern,
    side): :func:`usv_interfaces_py.domain.domain_outline`, the boundary the cost scores."""
    out = domain_outline(x, y, heading, axes, scale, n_points=n)
    return out[:, 0], out[:, 1]


def label_inside(ax, x: float, y: float, text: str, **kw) -> None:
    """A text label for the point (x, y) [data units], placed later by :func:`place_labels`:
    inside the axes and clear of every other label and of the legend."""
    ax.__dict__.setdefault('_usv_labels', []).append((float(x), float(y), text, kw))


#: label offsets tried [points], nearest first: 8 directions on rings of growing radius
_RINGS = (6.0, 16.0, 28.0, 42.0, 58.0, 76.0, 96.0, 120.0)
_DIRECTIONS = ((1, 0.4), (1, -1), (-1, 0.4), (-1, -1), (0, 1), (0, -1.6), (1, 1), (-1, 1))
LABEL_GID = 'usv_label'


def _overlaps(box, boxes, pad: float = 1.0) -> bool:
    return any(box.x0 < b.x1 + pad and b.x0 < box.x1 + pad and box.y0 < b.y1 + pad
               and b.y0 < box.y1 + pad for b in boxes)


def place_labels(ax, obstacles=()) -> list:
    """Draw the labels :func:`label_inside` queued on ``ax`` so that no two overlap and none
    leaves the axes or covers the legend (or an artist in ``obstacles``): each goes at the
    first offset from its point, nearest first, where its drawn box (matplotlib's
    ``get_window_extent``) is clear; one moved off its point gets a thin leader line. Call it
    once the limits and the legend are set. Returns the labels' Annotation artists (gid
    :data:`LABEL_GID`)."""
    queued = ax.__dict__.pop('_usv_labels', [])
    if not queued:
        return []
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    taken = [a.get_window_extent(renderer) for a in obstacles]
    legend = ax.get_legend()
    if legend is not None:
        taken.append(legend.get_window_extent(renderer))
    placed = []
    for x, y, text, kw in queued:
        kw = dict(kw)
        kw.pop('ha', None)
        kw.pop('va', None)
        zorder = kw.pop('zorder', 8)
        ann = ax.annotate(text.strip(), xy=(x, y), xytext=(0, 0), textcoords='offset points',
                          annotation_clip=False, zorder=zorder, gid=LABEL_GID, **kw)
        best = None
        for ring in _RINGS:
            for dx, dy in _DIRECTIONS:
                ann.set_position((dx * ring, dy * ring))
                ann.set_ha('left' if dx > 0 else 'right' if dx < 0 else 'center')
                ann.set_va('bottom' if dy > 0 else 'top' if dy < 0 else 'center')
                box = ann.get_window_extent(renderer)
                inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0
                          and box.y1 <= frame.y1)
                if inside and not _overlaps(box, taken):
                    best = (ring, box)
                    break
            if best is not None:
                break
        if best is None:  # no clear place within the rings: leave it out, never overlap
            ann.remove()
            continue
        ring, box = best
        if ring > _RINGS[1]:  # moved off its point: the same label with a leader line
            pos, ha, va = ann.get_position(), ann.get_ha(), ann.get_va()
            ann.remove()
            ann = ax.annotate(text.strip(), xy=(x, y), xytext=pos, textcoords='offset points',
                              ha=ha, va=va, annotation_clip=False, zorder=zorder, gid=LABEL_GID,
                              arrowprops={'arrowstyle': '-', 'lw': 0.4, 'shrinkA': 0,
                                          'shrinkB': 1, 'color': kw.get('color', 'k')}, **kw)
        taken.append(box)
        placed.append(ann)
    return placed


def vessel_position(v, t):
    return v.x + v.speed * math.cos(v.heading) * t, v.y + v.speed * math.sin(v.heading) * t


def draw_workspace(ax, scenario: Scenario, horizon_s: float) -> None:
    """Static obstacles (radius and radius + safety distance), start, goal, vessel tracks."""
    sd = scenario.ship_domain.usv_safety_distance
    for ox, oy, r in scenario.static_obstacles:
        ax.add_patch(_circle((ox, oy), r, fc='#8c8c8c', ec='k', lw=0.8, zorder=2))
        ax.add_patch(_circle((ox, oy), r + sd, fc='none', ec='#555555', ls='--', lw=0.6,
                             zorder=2))
    sx, sy = scenario.start[:2]
    gx, gy = scenario.goal
    ax.plot(sx, sy, 'ks', ms=7, zorder=6, label='start')
    ax.plot(gx, gy, 'k*', ms=12, zorder=6, label='goal')
    x0, x1b, y0, y1b = scenario.bounds
    ax.set_xlim(x0, x1b)
    ax.set_ylim(y0, y1b)
    for v in scenario.vessels:
        x1, y1 = vessel_position(v, horizon_s)
        ax.plot([v.x, x1], [v.y, y1], color='#444444', lw=1.0, ls=':', zorder=3)
        ax.annotate('', xy=vessel_position(v, min(horizon_s, 30.0)), xytext=(v.x, v.y),
                    arrowprops={'arrowstyle': '->', 'color': '#444444'}, zorder=3,
                    annotation_clip=True)
        label_inside(ax, v.x, v.y, f' V{v.id}', fontsize=8, color='#444444', zorder=3)
    ax.set_aspect('equal')
    ax.set_xlabel('x (east) [m]')
    ax.set_ylabel('y (north) [m]')


def _circle(center, r, **kw):
    from matplotlib.patches import Circle
    return Circle(center, r, **kw)


def draw_closest_domains(ax, scenario: Scenario, path: np.ndarray) -> None:
    """Each vessel's zones at the moment of its closest approach to ``path``."""
    if len(path) < 2 or not scenario.vessels:
        return
    dom = scenario.ship_domain
    t = np.linspace(path[0, 0], path[-1, 0], 400)
    ux = np.interp(t, path[:, 0], path[:, 1])
    uy = np.interp(t, path[:, 0], path[:, 2])
    for v in scenario.vessels:
        vx, vy = vessel_position(v, t)
        k = int(np.argmin(np.hypot(ux - vx, uy - vy)))
        axes = domain_axes(v.speed, v.length, v.beam, dom)
        for (name, color), scale in zip(ZONE_STYLE, (dom.green_scale, dom.blue_scale, 1.0)):
            px, py = domain_polygon(vx[k], vy[k], v.heading, axes, scale)
            ax.fill(px, py, color=color, alpha=0.10 if name != 'red' else 0.25, lw=0, zorder=3)
            ax.plot(px, py, color=color, lw=0.7, zorder=3)
        ax.plot([ux[k], vx[k]], [uy[k], vy[k]], color='k', lw=0.5, ls='-', zorder=4)
        label_inside(ax, vx[k], vy[k], f'V{v.id} t={t[k]:.0f}s', fontsize=7, zorder=5)


def plot_paths(scenario: Scenario, best: dict[str, np.ndarray], out: Path,
               title: str = '') -> Path:
    """Fig. 7-like figure: every algorithm's best path, obstacles, tracks and domains."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 8.5))
    horizon = max([p[-1, 0] for p in best.values() if len(p)] + [200.0])
    draw_workspace(ax, scenario, horizon)
    ref = None
    for alg, path in best.items():
        if len(path) < 2:
            continue
        ax.plot(path[:, 1], path[:, 2], color=COLORS.get(alg, 'k'), lw=1.8, zorder=5,
                label=f'{LABELS.get(alg, alg)}')
        stops = path[1:, 4] == 0.0
        if stops.any():
            ax.plot(path[1:, 1][stops], path[1:, 2][stops], 'o', color=COLORS.get(alg, 'k'),
                    ms=5, mfc='none', zorder=6)
        if ref is None:
            ref = path
    if ref is not None:
        draw_closest_domains(ax, scenario, ref)
    ax.legend(loc='upper left', fontsize=8)
    place_labels(ax)
    ax.set_title(title or f'{scenario.name}: best path of each algorithm '
                 '(domains at closest approach to the first)')
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_convergence(curves: dict[str, list[np.ndarray]], out: Path, title: str = '') -> Path:
    """Best objective so far per iteration: median over seeds, band = min..max."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for alg, runs in curves.items():
        if not runs:
            continue
        arr = np.array(runs, dtype=np.float64)
        arr[~np.isfinite(arr)] = np.nan
        it = np.arange(1, arr.shape[1] + 1)
        with np.errstate(all='ignore'):
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter('ignore', RuntimeWarning)
                med = np.nanmedian(arr, axis=0)
                lo = np.nanmin(arr, axis=0)
                hi = np.nanmax(arr, axis=0)
        ax.plot(it, med, color=COLORS.get(alg, 'k'), label=LABELS.get(alg, alg), lw=1.5)
        ax.fill_between(it, lo, hi, color=COLORS.get(alg, 'k'), alpha=0.15, lw=0)
    ax.set_xscale('log')
    ax.set_xlabel('iteration')
    ax.set_ylabel('best objective OF so far')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or 'Convergence (median over seeds, band = min..max)')
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out

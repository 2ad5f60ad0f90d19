"""``visualization_msgs/MarkerArray`` builders for ``/plan/markers`` (plain functions on arrays).

* static obstacles: one CYLINDER per circle ``[x, y, radius]``;
* predicted vessel tracks: one LINE_STRIP per vessel through its predicted positions;
* ship-domain zones (SPEC §5, eq. 12-14): red (the domain), blue and green (the
  domain scaled by ``zone_scales`` about the ellipse's centre) drawn as closed LINE_STRIP
  outlines by :func:`usv_interfaces_py.domain.domain_outline`, the same boundary the
  planner's cost and the simulator's judging use.

Each builder uses its own namespace and ids 0..n-1, so republishing replaces the
previous markers; prepend :func:`delete_all_marker` to also remove stale ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .domain import domain_outline
from .errors import ConversionError
from .topics import MAP_FRAME

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    'ZONE_COLORS',
    'delete_all_marker',
    'ship_domain_markers',
    'static_obstacle_markers',
    'track_markers',
]

RGBA = tuple[float, float, float, float]

#: Zone name -> RGBA colour.
ZONE_COLORS: dict[str, RGBA] = {
    'red': (1.0, 0.0, 0.0, 0.9),
    'blue': (0.0, 0.3, 1.0, 0.7),
    'green': (0.0, 0.8, 0.0, 0.6),
}


def _color(rgba: RGBA) -> ColorRGBA:
    r, g, b, a = (float(c) for c in rgba)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _base_marker(*, ns: str, marker_id: int, kind: int, stamp: Time, frame_id: str) -> Marker:
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.ns = ns
    m.id = marker_id
    m.type = kind
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    return m


def delete_all_marker(*, stamp: Time | None = None, frame_id: str = MAP_FRAME) -> Marker:
    """A DELETEALL marker: put it first in an array to clear everything shown before."""
    m = Marker()
    if stamp is not None:
        m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.action = Marker.DELETEALL
    return m


def static_obstacle_markers(
    static: ArrayLike,
    *,
    stamp: Time,
    frame_id: str = MAP_FRAME,
    ns: str = 'static_obstacles',
    height: float = 2.0,
    color: RGBA = (0.5, 0.5, 0.5, 0.8),
) -> MarkerArray:
    """Cylinders for static obstacles ``(n, 3)`` ``[x, y, radius]`` [m]."""
    arr = np.asarray(static, dtype=np.float64).reshape(-1, 3)
    out = MarkerArray()
    markers = []
    for i, (x, y, radius) in enumerate(arr):
        m = _base_marker(ns=ns, marker_id=i, kind=Marker.CYLINDER, stamp=stamp, frame_id=frame_id)
        m.pose.position.x = float(x)
        m.pose.position.y = float(y)
        m.pose.position.z = 0.5 * height
        m.scale.x = m.scale.y = 2.0 * float(radius)
        m.scale.z = float(height)
        m.color = _color(color)
        markers.append(m)
    out.markers = markers
    return out


def track_markers(
    tracks: Sequence[ArrayLike] | ArrayLike,
    *,
    stamp: Time,
    frame_id: str = MAP_FRAME,
    ns: str = 'predicted_tracks',
    width: float = 0.5,
    color: RGBA = (1.0, 0.6, 0.0, 0.9),
) -> MarkerArray:
    """Line strips through predicted positions: one ``(m, 2)`` array of ``[x, y]`` per vessel.

    ``tracks`` may be a sequence of such arrays or one ``(n_vessels, m, 2)`` array.
    """
    out = MarkerArray()
    markers = []
    for i, xy in enumerate(cast(Sequence[Any], tracks)):
        pts = np.asarray(xy, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] < 2:
            msg = f'track {i} must be an (m, 2) array of [x, y], got {pts.shape}'
            raise ConversionError(msg)
        m = _base_marker(ns=ns, marker_id=i, kind=Marker.LINE_STRIP, stamp=stamp,
                         frame_id=frame_id)
        m.scale.x = float(width)
        m.color = _color(color)
        m.points = [Point(x=float(p[0]), y=float(p[1]), z=0.0) for p in pts]
        markers.append(m)
    out.markers = markers
    return out


def ship_domain_markers(
    centers: ArrayLike,
    headings: ArrayLike,
    axes: ArrayLike,
    *,
    stamp: Time,
    frame_id: str = MAP_FRAME,
    zone_scales: tuple[float, float, float] = (1.0, 1.5, 2.0),
    ns: str = 'ship_domain',
    width: float = 0.3,
    n_points: int = 48,
) -> MarkerArray:
    """Red/blue/green domain ellipses for ``n`` vessels.

    ``centers (n, 2)`` [m], ``headings (n,)`` [rad], ``axes (n, 3)`` ``(fore, stern, side)``
    [m] of the red zone; ``zone_scales`` multiplies them for red, blue, green (SPEC §5
    defaults 1, 1.5, 2). Namespaces ``{ns}/red`` etc.; marker id = vessel index.
    """
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    h = np.asarray(headings, dtype=np.float64).reshape(-1)
    a = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
    if not (len(c) == len(h) == len(a)):
        msg = f'centers, headings and axes disagree in length: {len(c)}, {len(h)}, {len(a)}'
        raise ConversionError(msg)
    out = MarkerArray()
    markers = []
    for zone, scale in zip(('red', 'blue', 'green'), zone_scales, strict=True):
        for i in range(len(c)):
            outline = domain_outline(float(c[i, 0]), float(c[i, 1]), float(h[i]), a[i], scale,
                                     n_points=n_points)
            m = _base_marker(ns=f'{ns}/{zone}', marker_id=i, kind=Marker.LINE_STRIP,
                             stamp=stamp, frame_id=frame_id)
            m.scale.x = float(width)
            m.color = _color(ZONE_COLORS[zone])
            m.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in outline]
            markers.append(m)
    out.markers = markers
    return out

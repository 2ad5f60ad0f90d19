"""``visualization_msgs/MarkerArray`` builders for ``/plan/markers`` (plain functions on arrays).

* static obstacles: one CYLINDER per circle ``[x, y, radius]``;
* predicted vessel tracks: one LINE_STRIP per vessel through its predicted positions;
* ship-domain zones (SPEC §5, eq. 12-14): red (the domain), blue and green (the
  domain scaled by ``zone_scales`` about the ellipse's centre) drawn as closed LINE_STRIP
  outlines by :func:`usv_interfaces_py.domain.domain_outline`, the same boundary the
  planner's cost and the simulator's judging use.

* the scene (:func:`scene_markers`, ``/scene/markers``): islands with their safety margins,
  the USV's and each vessel's hull at the current time, each vessel's red/blue/green domain
  there, the plan in force and the flown track — what RViz, the Foxglove app and any bag
  viewer draw of a run, live or afterwards.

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

from .domain import domain_axes, domain_outline
from .errors import ConversionError
from .topics import MAP_FRAME

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    'ZONE_COLORS',
    'delete_all_marker',
    'Scene',
    'scene_markers',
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
            m.points = [Point(x=x, y=y) for x, y in np.asarray(outline)[:, :2].tolist()]
            markers.append(m)
    out.markers = markers
    return out


#: ``scene_markers``' namespaces (a viewer can toggle each)
SCENE_NS = ('scene/islands', 'scene/island_margins', 'scene/usv', 'scene/vessels',
            'scene/vessel_labels', 'scene/domain/red', 'scene/domain/blue',
            'scene/domain/green', 'scene/plan', 'scene/track')


def _yaw_quaternion(m: Marker, yaw: float) -> None:
    m.pose.orientation.z = float(np.sin(0.5 * yaw))
    m.pose.orientation.w = float(np.cos(0.5 * yaw))


def _hull(ns: str, i: int, x: float, y: float, yaw: float, length: float, beam: float, *,
          stamp: Time, frame_id: str, color: RGBA) -> Marker:
    m = _base_marker(ns=ns, marker_id=i, kind=Marker.CUBE, stamp=stamp, frame_id=frame_id)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), 1.0
    _yaw_quaternion(m, yaw)
    m.scale.x, m.scale.y, m.scale.z = float(length), float(beam), 2.0
    m.color = _color(color)
    return m


def _line(ns: str, i: int, xy: np.ndarray, *, stamp: Time, frame_id: str, width: float,
          color: RGBA) -> Marker:
    m = _base_marker(ns=ns, marker_id=i, kind=Marker.LINE_STRIP, stamp=stamp,
                     frame_id=frame_id)
    if len(xy) < 2:  # nothing to draw (RViz refuses a strip of < 2 points): remove it
        m.action = Marker.DELETE
        return m
    m.scale.x = float(width)
    m.color = _color(color)
    m.points = [Point(x=x, y=y) for x, y in np.asarray(xy, dtype=np.float64)[:, :2].tolist()]
    return m


def scene_markers(
    *,
    stamp: Time,
    islands: ArrayLike,
    safety_distance: float,
    usv_pose: ArrayLike,
    usv_size: tuple[float, float],
    vessels: ArrayLike,
    domain: Any,
    plan_xy: ArrayLike = (),
    track_xy: ArrayLike = (),
    frame_id: str = MAP_FRAME,
    n_points: int = 36,
) -> MarkerArray:
    """The scene of a run at one time, for ``/scene/markers``.

    ``islands (n, 3)`` ``[x, y, radius]`` [m] and the USV's ``safety_distance`` [m] (a
    CYLINDER per island, a LINE_STRIP circle at radius + safety distance); ``usv_pose`` (x,
    y, yaw) [m, m, rad] and ``usv_size`` (length, beam) [m]: the USV's hull (a CUBE);
    ``vessels (k, 9)`` rows ``(id, x, y, vx, vy, heading, speed, length, beam)`` (what
    ``usv_sim.Simulation.vessels`` returns): each hull (CUBE), its id (TEXT) and its red,
    blue and green zones from :func:`usv_interfaces_py.domain.domain_axes` with ``domain``
    (a ``ShipDomain``) — the same zones the simulator judges; ``plan_xy (m, 2)`` the plan in
    force, ``track_xy (j, 2)`` the flown track (LINE_STRIPs; fewer than 2 points: DELETE).
    Namespaces :data:`SCENE_NS`; marker id = island or vessel index. One call of
    :class:`Scene` (which keeps the islands' markers between calls).
    """
    return Scene(islands=islands, safety_distance=safety_distance, usv_size=usv_size,
                 domain=domain, frame_id=frame_id, n_points=n_points).markers(
        stamp=stamp, usv_pose=usv_pose, vessels=vessels, plan_xy=plan_xy, track_xy=track_xy)


class Scene:
    """:func:`scene_markers` for one run: the islands and their margins, which do not move,
    are built once (:meth:`markers` re-stamps them; the arrays it returns share them, so
    serialise or copy one before the next call), the rest at each call."""

    def __init__(self, *, islands: ArrayLike, safety_distance: float,
                 usv_size: tuple[float, float], domain: Any, frame_id: str = MAP_FRAME,
                 n_points: int = 36) -> None:
        isl = np.asarray(islands, dtype=np.float64).reshape(-1, 3)
        self.usv_size = (float(usv_size[0]), float(usv_size[1]))
        self.domain = domain
        self.frame_id = frame_id
        self.n_points = int(n_points)
        stamp = Time()
        self._static = static_obstacle_markers(isl, stamp=stamp, frame_id=frame_id,
                                               ns=SCENE_NS[0],
                                               color=(0.45, 0.45, 0.45, 0.9)).markers
        ang = np.linspace(0.0, 2.0 * np.pi, self.n_points + 1)
        for i, (x, y, r) in enumerate(isl):
            ring = np.column_stack([x + (r + safety_distance) * np.cos(ang),
                                    y + (r + safety_distance) * np.sin(ang)])
            self._static.append(_line(SCENE_NS[1], i, ring, stamp=stamp, frame_id=frame_id,
                                      width=4.0, color=(0.3, 0.3, 0.3, 0.8)))

    def markers(self, *, stamp: Time, usv_pose: ArrayLike, vessels: ArrayLike,
                plan_xy: ArrayLike = (), track_xy: ArrayLike = ()) -> MarkerArray:
        """The scene at ``stamp`` (arguments as :func:`scene_markers`)."""
        frame_id, domain = self.frame_id, self.domain
        ves = np.asarray(vessels, dtype=np.float64).reshape(-1, 9)
        for m in self._static:
            m.header.stamp = stamp
        markers = list(self._static)
        ux, uy, uyaw = (float(v) for v in np.asarray(usv_pose, dtype=np.float64)[:3])
        markers.append(_hull(SCENE_NS[2], 0, ux, uy, uyaw, self.usv_size[0], self.usv_size[1],
                             stamp=stamp, frame_id=frame_id, color=(0.0, 0.0, 0.0, 1.0)))
        for i, (vid, x, y, _vx, _vy, heading, speed, length, beam) in enumerate(ves):
            markers.append(_hull(SCENE_NS[3], i, x, y, heading, length, beam, stamp=stamp,
                                 frame_id=frame_id, color=(0.55, 0.27, 0.07, 1.0)))
            label = _base_marker(ns=SCENE_NS[4], marker_id=i, kind=Marker.TEXT_VIEW_FACING,
                                 stamp=stamp, frame_id=frame_id)
            label.pose.position.x, label.pose.position.y = float(x), float(y)
            label.pose.position.z = 40.0
            label.scale.z = 80.0
            label.color = _color((0.1, 0.1, 0.1, 1.0))
            label.text = f'V{int(vid)}'
            markers.append(label)
        if len(ves):
            axes = np.array([domain_axes(float(v[6]), float(v[7]), float(v[8]), domain)
                             for v in ves])
            zones = ship_domain_markers(ves[:, 1:3], ves[:, 5], axes, stamp=stamp,
                                        frame_id=frame_id, ns='scene/domain', width=3.0,
                                        zone_scales=(1.0, domain.blue_scale,
                                                     domain.green_scale),
                                        n_points=self.n_points)
            markers += zones.markers
        plan = np.asarray(plan_xy, dtype=np.float64).reshape(-1, 2)
        track = np.asarray(track_xy, dtype=np.float64).reshape(-1, 2)
        markers.append(_line(SCENE_NS[8], 0, plan, stamp=stamp, frame_id=frame_id, width=6.0,
                             color=(0.12, 0.47, 0.71, 0.9)))
        markers.append(_line(SCENE_NS[9], 0, track, stamp=stamp, frame_id=frame_id, width=8.0,
                             color=(0.0, 0.0, 0.0, 1.0)))
        out = MarkerArray()
        out.markers = markers
        return out

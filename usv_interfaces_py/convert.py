"""ROS message <-> numpy conversion, done once at the edge (SPEC §4).

Everything outside ``usv_interfaces_py`` works on arrays; this module is where
the wire formats live. Units: metres [m], seconds [s], radians [rad], m/s.
Frames: ``map`` is ENU (REP 103), yaw [rad] counter-clockwise from +x.

Array layouts
-------------
* state ``(6,)``: ``[x, y, yaw, u, v, r]`` -- position in ``map`` [m], yaw [rad],
  body-frame surge/sway [m/s] and yaw rate [rad/s] (``nav_msgs/Odometry`` twist
  is in ``child_frame_id``, i.e. the body frame).
* tracks ``(n, 7)``: ``[x, y, vx, vy, length, beam, id]`` (:data:`TRACK_FIELDS`),
  velocities in ``map`` [m/s], length/beam [m]. On the wire: ``PointCloud2``,
  one point per vessel, all FLOAT32 (``id`` too: integers are exact up to
  2**24). Readers accept any numeric field datatype (e.g. a tracker's UINT32 id).
* static obstacles ``(n, 3)``: ``[x, y, radius]`` (:data:`STATIC_FIELDS`).
* path ``(n, 5)``: ``[t, x, y, heading, speed]`` -- planned arrival time [s]
  (the pose stamp), position [m], heading [rad], speed [m/s].

NaN policy: the cloud readers return every point, NaN rows included; use
:func:`finite_rows` to drop them (the caller decides). Writers set ``is_dense``
to whether all values are finite.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .diagnostics import DiagnosticLevel, make_diagnostic_array, make_diagnostic_status
from .errors import ConversionError
from .markers import (
    delete_all_marker,
    ship_domain_markers,
    static_obstacle_markers,
    track_markers,
)
from .topics import BASE_FRAME, MAP_FRAME, POWER_LAYOUT_LABEL

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    'STATIC_FIELDS',
    'TRACK_FIELDS',
    'DiagnosticLevel',
    'array_to_cloud',
    'array_to_odom',
    'array_to_path',
    'cloud_to_array',
    'cloud_to_static',
    'cloud_to_tracks',
    'delete_all_marker',
    'finite_rows',
    'goal_to_pose_stamped',
    'make_diagnostic_array',
    'make_diagnostic_status',
    'msg_to_power',
    'ns_to_stamp',
    'odom_to_array',
    'path_to_array',
    'pose_stamped_to_goal',
    'power_to_msg',
    'quaternion_to_yaw',
    'sec_to_stamp',
    'ship_domain_markers',
    'stamp_to_ns',
    'stamp_to_sec',
    'static_obstacle_markers',
    'static_to_cloud',
    'track_markers',
    'tracks_to_cloud',
    'yaw_to_quaternion',
]

TRACK_FIELDS: tuple[str, ...] = ('x', 'y', 'vx', 'vy', 'length', 'beam', 'id')
STATIC_FIELDS: tuple[str, ...] = ('x', 'y', 'radius')

_NS_PER_S = 1_000_000_000
_INT32_MAX = 2**31 - 1

# PointField datatype -> numpy scalar type (little-endian; byte order fixed per cloud).
_POINTFIELD_DTYPES: dict[int, str] = {
    PointField.INT8: 'i1',
    PointField.UINT8: 'u1',
    PointField.INT16: 'i2',
    PointField.UINT16: 'u2',
    PointField.INT32: 'i4',
    PointField.UINT32: 'u4',
    PointField.FLOAT32: 'f4',
    PointField.FLOAT64: 'f8',
}


# --- time ------------------------------------------------------------------------------
def stamp_to_ns(stamp: Time) -> int:
    """``builtin_interfaces/Time`` -> integer nanoseconds."""
    return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(t_ns: int) -> Time:
    """Integer nanoseconds -> ``builtin_interfaces/Time`` (``sec`` floors, ``nanosec`` in [0, 1e9))."""
    sec, nanosec = divmod(int(t_ns), _NS_PER_S)
    if not -(2**31) <= sec <= _INT32_MAX:
        msg = f'time {t_ns} ns does not fit builtin_interfaces/Time (int32 seconds)'
        raise ConversionError(msg)
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_sec(stamp: Time) -> float:
    """``builtin_interfaces/Time`` -> seconds [s] (the double nearest ``sec + nanosec/1e9``)."""
    return int(stamp.sec) + int(stamp.nanosec) / _NS_PER_S


def sec_to_stamp(t: float) -> Time:
    """Seconds [s] -> ``builtin_interfaces/Time``, rounded to the nearest nanosecond.

    ``stamp_to_sec(sec_to_stamp(t))`` returns ``t`` to within 0.5 ns (plus one
    ulp), the wire's resolution. Whole and fractional parts are split before
    scaling so large times keep their nanoseconds.
    """
    if not math.isfinite(t):
        msg = f'cannot stamp a non-finite time {t!r} s'
        raise ConversionError(msg)
    whole = math.floor(t)
    nanosec = round((t - whole) * _NS_PER_S)
    return ns_to_stamp(int(whole) * _NS_PER_S + int(nanosec))


# --- orientation -----------------------------------------------------------------------
def yaw_to_quaternion(yaw: float) -> Quaternion:
    """Rotation by ``yaw`` [rad] about +z as a ``geometry_msgs/Quaternion``."""
    half = 0.5 * float(yaw)
    return Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw [rad] in (-pi, pi] of a quaternion (ZYX convention; roll/pitch ignored)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


# --- odometry --------------------------------------------------------------------------
def odom_to_array(msg: Odometry) -> npt.NDArray[np.float64]:
    """``nav_msgs/Odometry`` -> state ``[x, y, yaw, u, v, r]`` (float64, shape (6,))."""
    p = msg.pose.pose.position
    lin = msg.twist.twist.linear
    return np.array(
        [p.x, p.y, quaternion_to_yaw(msg.pose.pose.orientation), lin.x, lin.y,
         msg.twist.twist.angular.z],
        dtype=np.float64,
    )


def array_to_odom(
    state: ArrayLike,
    stamp: Time,
    *,
    frame_id: str = MAP_FRAME,
    child_frame_id: str = BASE_FRAME,
) -> Odometry:
    """State ``[x, y, yaw, u, v, r]`` -> ``nav_msgs/Odometry`` (covariances left zero)."""
    s = np.asarray(state, dtype=np.float64).reshape(-1)
    if s.shape != (6,):
        msg = f'state must have 6 elements [x, y, yaw, u, v, r], got shape {np.shape(state)}'
        raise ConversionError(msg)
    odom = Odometry()
    odom.header.stamp = stamp
    odom.header.frame_id = frame_id
    odom.child_frame_id = child_frame_id
    odom.pose.pose.position.x = float(s[0])
    odom.pose.pose.position.y = float(s[1])
    odom.pose.pose.orientation = yaw_to_quaternion(float(s[2]))
    odom.twist.twist.linear.x = float(s[3])
    odom.twist.twist.linear.y = float(s[4])
    odom.twist.twist.angular.z = float(s[5])
    return odom


# --- point clouds ----------------------------------------------------------------------
def finite_rows(rows: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
    """Boolean mask of rows without NaN/inf, e.g. ``tracks[finite_rows(tracks)]``."""
    return np.all(np.isfinite(rows), axis=1)


def array_to_cloud(
    rows: ArrayLike,
    fields: Sequence[str],
    stamp: Time,
    *,
    frame_id: str = MAP_FRAME,
) -> PointCloud2:
    """Rows ``(n, len(fields))`` -> unorganised little-endian FLOAT32 ``PointCloud2``."""
    arr = np.asarray(rows, dtype=np.float64)
    if arr.size == 0:
        arr = arr.reshape(0, len(fields))
    if arr.ndim != 2 or arr.shape[1] != len(fields):
        msg = f'expected an (n, {len(fields)}) array for fields {tuple(fields)}, got {arr.shape}'
        raise ConversionError(msg)
    n = arr.shape[0]
    dtype = np.dtype({'names': list(fields), 'formats': ['<f4'] * len(fields)})
    packed = np.empty(n, dtype=dtype)
    for i, name in enumerate(fields):
        packed[name] = arr[:, i]

    cloud = PointCloud2()
    cloud.header.stamp = stamp
    cloud.header.frame_id = frame_id
    cloud.height = 1
    cloud.width = n
    cloud.fields = [
        PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
        for i, name in enumerate(fields)
    ]
    cloud.is_bigendian = False
    cloud.point_step = dtype.itemsize
    cloud.row_step = dtype.itemsize * n
    cloud.is_dense = bool(np.all(np.isfinite(arr)))
    cloud.data = packed.tobytes()
    return cloud


def cloud_to_array(msg: PointCloud2, fields: Sequence[str]) -> npt.NDArray[np.float64]:
    """``PointCloud2`` -> float64 ``(height*width, len(fields))`` in the order of ``fields``.

    Honours each field's offset and datatype, ``point_step``, ``row_step`` and
    ``is_bigendian``; extra fields are ignored. NaN rows are kept.
    """
    by_name = {f.name: f for f in msg.fields}
    missing = [name for name in fields if name not in by_name]
    if missing:
        have = [f.name for f in msg.fields]
        msg_ = f'PointCloud2 lacks field(s) {missing}; it has {have}'
        raise ConversionError(msg_)
    order = '>' if msg.is_bigendian else '<'
    formats = []
    for name in fields:
        f = by_name[name]
        if f.datatype not in _POINTFIELD_DTYPES:
            msg_ = f'PointCloud2 field {name!r} has unknown datatype {f.datatype}'
            raise ConversionError(msg_)
        if f.count != 1:
            msg_ = f'PointCloud2 field {name!r} has count {f.count}; only 1 is supported'
            raise ConversionError(msg_)
        formats.append(order + _POINTFIELD_DTYPES[f.datatype])
    height, width, point_step = int(msg.height), int(msg.width), int(msg.point_step)
    n = height * width
    if n == 0:
        return np.empty((0, len(fields)), dtype=np.float64)
    dtype = np.dtype({
        'names': list(fields),
        'formats': formats,
        'offsets': [int(by_name[name].offset) for name in fields],
        'itemsize': point_step,
    })
    raw = np.frombuffer(msg.data, dtype=np.uint8)
    row_step = int(msg.row_step)
    if raw.size < (height - 1) * row_step + width * point_step:
        msg_ = (f'PointCloud2 data has {raw.size} bytes, too few for {height}x{width} points '
                f'of {point_step} bytes (row_step {row_step})')
        raise ConversionError(msg_)
    rows = [
        np.frombuffer(raw[r * row_step: r * row_step + width * point_step].tobytes(), dtype=dtype)
        for r in range(height)
    ]
    points = rows[0] if height == 1 else np.concatenate(rows)
    out = np.empty((n, len(fields)), dtype=np.float64)
    for i, name in enumerate(fields):
        out[:, i] = points[name]
    return out


def tracks_to_cloud(tracks: ArrayLike, stamp: Time, *, frame_id: str = MAP_FRAME) -> PointCloud2:
    """Vessel tracks ``(n, 7)`` ``[x, y, vx, vy, length, beam, id]`` -> ``PointCloud2``."""
    return array_to_cloud(tracks, TRACK_FIELDS, stamp, frame_id=frame_id)


def cloud_to_tracks(msg: PointCloud2) -> npt.NDArray[np.float64]:
    """``PointCloud2`` -> tracks ``(n, 7)`` (NaN rows kept; see :func:`finite_rows`)."""
    return cloud_to_array(msg, TRACK_FIELDS)


def static_to_cloud(static: ArrayLike, stamp: Time, *, frame_id: str = MAP_FRAME) -> PointCloud2:
    """Static obstacles ``(n, 3)`` ``[x, y, radius]`` -> ``PointCloud2``."""
    return array_to_cloud(static, STATIC_FIELDS, stamp, frame_id=frame_id)


def cloud_to_static(msg: PointCloud2) -> npt.NDArray[np.float64]:
    """``PointCloud2`` -> static obstacles ``(n, 3)`` (NaN rows kept)."""
    return cloud_to_array(msg, STATIC_FIELDS)


# --- path ------------------------------------------------------------------------------
def path_to_array(msg: Path) -> npt.NDArray[np.float64]:
    """``nav_msgs/Path`` -> ``(n, 5)`` ``[t, x, y, heading, speed]``.

    ``t`` is each pose's stamp [s] (planned arrival time), heading [rad] comes
    from the orientation. Speed is not on the wire: row i's speed is the length
    of segment i-1 -> i over its duration [m/s]; row 0 copies row 1 (0 for a
    single pose). A zero-duration segment gets speed 0 if it has zero length
    and NaN otherwise (an inconsistent plan: the caller decides).
    """
    n = len(msg.poses)
    out = np.zeros((n, 5), dtype=np.float64)
    for i, ps in enumerate(msg.poses):
        out[i, 0] = stamp_to_sec(ps.header.stamp)
        out[i, 1] = ps.pose.position.x
        out[i, 2] = ps.pose.position.y
        out[i, 3] = quaternion_to_yaw(ps.pose.orientation)
    if n >= 2:
        dist = np.hypot(np.diff(out[:, 1]), np.diff(out[:, 2]))
        dt = np.diff(out[:, 0])
        speed = np.where(dist == 0.0, 0.0, np.nan)
        moving = dt > 0.0
        speed[moving] = dist[moving] / dt[moving]
        out[1:, 4] = speed
        out[0, 4] = speed[0]
    return out


def array_to_path(
    rows: ArrayLike,
    *,
    frame_id: str = MAP_FRAME,
    stamp: Time | None = None,
) -> Path:
    """``(n, 5)`` ``[t, x, y, heading, speed]`` -> ``nav_msgs/Path``.

    Each pose's stamp is ``t``; its orientation is ``heading`` about +z. The
    speed column is implied by the poses and not sent. The path header's stamp
    is ``stamp`` if given, else the first pose's stamp (zero for an empty path).
    """
    arr = np.asarray(rows, dtype=np.float64)
    if arr.size == 0:
        arr = arr.reshape(0, 5)
    if arr.ndim != 2 or arr.shape[1] != 5:
        msg = f'path rows must be (n, 5) [t, x, y, heading, speed], got {arr.shape}'
        raise ConversionError(msg)
    path = Path()
    path.header.frame_id = frame_id
    poses = []
    for t, x, y, heading, _speed in arr:
        ps = PoseStamped()
        ps.header.frame_id = frame_id
        ps.header.stamp = sec_to_stamp(float(t))
        ps.pose.position.x = float(x)
        ps.pose.position.y = float(y)
        ps.pose.orientation = yaw_to_quaternion(float(heading))
        poses.append(ps)
    path.poses = poses
    if stamp is not None:
        path.header.stamp = stamp
    elif poses:
        path.header.stamp = poses[0].header.stamp
    return path


# --- goal ------------------------------------------------------------------------------
def pose_stamped_to_goal(msg: PoseStamped) -> tuple[float, float]:
    """``geometry_msgs/PoseStamped`` (RViz's goal tool) -> goal ``(x, y)`` [m]."""
    return float(msg.pose.position.x), float(msg.pose.position.y)


def goal_to_pose_stamped(
    x: float,
    y: float,
    stamp: Time,
    *,
    yaw: float = 0.0,
    frame_id: str = MAP_FRAME,
) -> PoseStamped:
    """Goal ``(x, y)`` [m] (and optional ``yaw`` [rad]) -> ``geometry_msgs/PoseStamped``."""
    ps = PoseStamped()
    ps.header.stamp = stamp
    ps.header.frame_id = frame_id
    ps.pose.position.x = float(x)
    ps.pose.position.y = float(y)
    ps.pose.orientation = yaw_to_quaternion(yaw)
    return ps


# --- power -----------------------------------------------------------------------------
def power_to_msg(power: float, energy: float) -> Float64MultiArray:
    """Electrical power [W] and energy used [J] -> ``std_msgs/Float64MultiArray`` (see topics)."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=POWER_LAYOUT_LABEL, size=2, stride=2)]
    msg.data = [float(power), float(energy)]
    return msg


def msg_to_power(msg: Float64MultiArray) -> tuple[float, float]:
    """``std_msgs/Float64MultiArray`` -> ``(power [W], energy [J])``."""
    if len(msg.data) != 2:
        msg_ = f'power message must carry [power_W, energy_J], got {len(msg.data)} values'
        raise ConversionError(msg_)
    return float(msg.data[0]), float(msg.data[1])

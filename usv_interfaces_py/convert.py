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

Cloud layout rules (readers fail closed): before any byte is viewed,
:func:`cloud_to_array` checks the layout and raises :class:`ConversionError`
naming the field or value if

* a field name is declared twice, or a requested field is missing, has an
  unknown datatype (not 1..8) or a ``count`` other than 1;
* ``point_step`` is 0 (or negative), or over 2**31 - 1 bytes (numpy's limit);
* any declared field of known datatype (requested or not; ``size*count``
  bytes) has a negative offset, ends past ``point_step`` or overlaps another
  such field (fields of unknown datatype that are not requested are ignored);
* ``height*width`` exceeds :data:`MAX_CLOUD_POINTS` (1,000,000 points);
* a cloud with points has ``row_step < width*point_step`` -- for every
  ``height``, 1 included (the writers set ``row_step = width*point_step``);
* ``data`` holds fewer than ``(height-1)*row_step + width*point_step`` bytes
  (extra bytes, e.g. row padding, are ignored).

Only then is the buffer viewed, so no other exception type escapes. An empty
cloud (``height*width == 0``) returns ``(0, len(fields))`` once its fields
pass the checks above. The other readers (odometry, path, goal, power) raise
only :class:`ConversionError` too (for objects that are not the expected
message or hold non-numeric values); they do not check physical bounds.

NaN policy: the readers return non-finite values as they are; the cloud
readers return every point, NaN rows included; use :func:`finite_rows` to drop
them (the caller decides). Writers set ``is_dense`` to whether all values are
finite.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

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
from .tracks import TRACK_FIELDS

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    'MAX_CLOUD_POINTS',
    'STATIC_FIELDS',
    'TRACK_FIELDS',
    'DiagnosticLevel',
    'array_to_cloud',
    'array_to_odom',
    'array_to_path',
    'cloud_rows',
    'cloud_to_array',
    'cloud_to_static',
    'cloud_to_tracks',
    'delete_all_marker',
    'finite_rows',
    'goal_to_pose_stamped',
    'make_diagnostic_array',
    'make_diagnostic_status',
    'msg_to_power',
    'ns_to_sec',
    'ns_to_stamp',
    'odom_to_array',
    'path_to_array',
    'pose_stamped_to_goal',
    'power_to_msg',
    'quaternion_to_yaw',
    'sec_to_ns',
    'sec_to_stamp',
    'ship_domain_markers',
    'stamp_to_ns',
    'stamp_to_sec',
    'static_obstacle_markers',
    'static_to_cloud',
    'track_markers',
    'tracks_to_cloud',
    'yaw_from_quaternion',
    'yaw_to_quaternion',
]

STATIC_FIELDS: tuple[str, ...] = ('x', 'y', 'radius')

#: Most points (``height*width``) a cloud reader accepts; a larger cloud is refused.
MAX_CLOUD_POINTS = 1_000_000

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
_POINTFIELD_NAMES: dict[int, str] = {
    PointField.INT8: 'INT8', PointField.UINT8: 'UINT8', PointField.INT16: 'INT16',
    PointField.UINT16: 'UINT16', PointField.INT32: 'INT32', PointField.UINT32: 'UINT32',
    PointField.FLOAT32: 'FLOAT32', PointField.FLOAT64: 'FLOAT64',
}


# --- validation helpers (ConversionError, never TypeError & co.) ------------------------
def _index(value: object, what: str) -> int:
    """``value`` as an exact integer (``operator.index``), else :class:`ConversionError`."""
    try:
        return operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        msg = f'{what} must be an integer, got {value!r}'
        raise ConversionError(msg) from None


def _int(value: object, what: str) -> int:
    """``int(value)`` (stamps: truncates like ``int``), else :class:`ConversionError`."""
    try:
        return int(cast(Any, value))
    except (TypeError, ValueError, OverflowError):
        msg = f'{what} must be an integer, got {value!r}'
        raise ConversionError(msg) from None


def _float(value: object, what: str) -> float:
    """``float(value)`` (NaN/inf kept), else :class:`ConversionError`."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        msg = f'{what} must be a number, got {value!r}'
        raise ConversionError(msg) from None


def _attr(obj: object, path: str, what: str) -> Any:
    """``obj.<path>`` (dotted), else :class:`ConversionError` naming ``what`` (untyped: a
    field of a ROS message, checked by the caller)."""
    for name in path.split('.'):
        try:
            obj = getattr(obj, name)
        except AttributeError:
            msg = f'{what} has no {path!r}'
            raise ConversionError(msg) from None
    return obj


def _is_sequence(value: object) -> bool:
    """A list, tuple, array.array or numpy array (what rclpy, rosbags and mcap_ros2 give)."""
    return isinstance(value, (Sequence, np.ndarray)) or (
        hasattr(value, '__len__') and hasattr(value, '__getitem__') and not isinstance(
            value, (str, bytes, dict)))


# --- time ------------------------------------------------------------------------------
def stamp_to_ns(stamp: Time) -> int:
    """``builtin_interfaces/Time`` -> integer nanoseconds (``sec*1e9 + nanosec``)."""
    return (_int(_attr(stamp, 'sec', 'stamp'), 'stamp sec') * _NS_PER_S
            + _int(_attr(stamp, 'nanosec', 'stamp'), 'stamp nanosec'))


def ns_to_stamp(t_ns: int) -> Time:
    """Integer nanoseconds -> ``builtin_interfaces/Time`` (``sec`` floors, ``nanosec`` in
    [0, 1e9))."""
    sec, nanosec = divmod(int(t_ns), _NS_PER_S)
    if not -(2**31) <= sec <= _INT32_MAX:
        msg = f'time {t_ns} ns does not fit builtin_interfaces/Time (int32 seconds)'
        raise ConversionError(msg)
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_sec(stamp: Time) -> float:
    """``builtin_interfaces/Time`` -> seconds [s] (the double nearest ``sec + nanosec/1e9``).

    A ``nanosec`` of 1e9 or more (not normalised) is added as it is, like rclpy's ``Time``.
    """
    sec = _int(_attr(stamp, 'sec', 'stamp'), 'stamp sec')
    nanosec = _int(_attr(stamp, 'nanosec', 'stamp'), 'stamp nanosec')
    try:
        return sec + nanosec / _NS_PER_S
    except OverflowError:
        msg = f'stamp sec={sec} nanosec={nanosec} does not fit a double'
        raise ConversionError(msg) from None


def ns_to_sec(t_ns: int) -> float:
    """Integer nanoseconds (a clock's or a bag's time) -> seconds [s], as
    :func:`stamp_to_sec` reads the same time as a stamp."""
    sec, nanosec = divmod(int(t_ns), _NS_PER_S)
    return sec + nanosec / _NS_PER_S


def sec_to_ns(t: float) -> int:
    """Seconds [s] -> integer nanoseconds, rounded to the nearest nanosecond (whole and
    fractional parts split before scaling, so large times keep their nanoseconds)."""
    if not math.isfinite(t):
        msg = f'cannot stamp a non-finite time {t!r} s'
        raise ConversionError(msg)
    whole = math.floor(t)
    return int(whole) * _NS_PER_S + int(round((t - whole) * _NS_PER_S))


def sec_to_stamp(t: float) -> Time:
    """Seconds [s] -> ``builtin_interfaces/Time``, rounded to the nearest nanosecond
    (:func:`sec_to_ns`).

    ``stamp_to_sec(sec_to_stamp(t))`` returns ``t`` to within 0.5 ns (plus one
    ulp), the wire's resolution.
    """
    return ns_to_stamp(sec_to_ns(t))


# --- orientation -----------------------------------------------------------------------
def yaw_to_quaternion(yaw: float) -> Quaternion:
    """Rotation by ``yaw`` [rad] about +z as a ``geometry_msgs/Quaternion``."""
    half = 0.5 * float(yaw)
    return Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Yaw [rad] in (-pi, pi] of a quaternion (ZYX convention; roll/pitch ignored)."""
    return yaw_from_quaternion(q.x, q.y, q.z, q.w)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw [rad] in (-pi, pi] of the quaternion (x, y, z, w) (ZYX; roll/pitch ignored)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


# --- odometry --------------------------------------------------------------------------
def odom_to_array(msg: Odometry) -> npt.NDArray[np.float64]:
    """``nav_msgs/Odometry`` -> state ``[x, y, yaw, u, v, r]`` (float64, shape (6,))."""

    def leaf(path: str) -> float:
        return _float(_attr(msg, path, 'odometry'), f'odometry {path}')

    qx, qy, qz, qw = (leaf(f'pose.pose.orientation.{c}') for c in 'xyzw')
    return np.array(
        [leaf('pose.pose.position.x'), leaf('pose.pose.position.y'),
         yaw_from_quaternion(qx, qy, qz, qw),
         leaf('twist.twist.linear.x'), leaf('twist.twist.linear.y'),
         leaf('twist.twist.angular.z')],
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
    return cast(npt.NDArray[np.bool_], np.all(np.isfinite(rows), axis=1))


def cloud_rows(rows: ArrayLike, fields: Sequence[str]) -> npt.NDArray[np.float64]:
    """``rows`` as a float64 ``(n, len(fields))`` array (empty input: ``(0, len(fields))``),
    else :class:`ConversionError` naming the shape."""
    arr = np.asarray(rows, dtype=np.float64)
    if arr.size == 0:
        arr = arr.reshape(0, len(fields))
    if arr.ndim != 2 or arr.shape[1] != len(fields):
        msg = f'expected an (n, {len(fields)}) array for fields {tuple(fields)}, got {arr.shape}'
        raise ConversionError(msg)
    return arr


def array_to_cloud(
    rows: ArrayLike,
    fields: Sequence[str],
    stamp: Time,
    *,
    frame_id: str = MAP_FRAME,
) -> PointCloud2:
    """Rows ``(n, len(fields))`` -> unorganised little-endian FLOAT32 ``PointCloud2``."""
    arr = cloud_rows(rows, fields)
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


def _cloud_field_layout(msg: PointCloud2) -> list[tuple[str, int, int, int]]:
    """Declared fields as ``(name, offset, datatype, count)``; names are unique strings."""
    fields = _attr(msg, 'fields', 'PointCloud2')
    if not _is_sequence(fields):
        text = f'PointCloud2 fields must be a sequence of PointField, got {type(fields).__name__}'
        raise ConversionError(text)
    layout: list[tuple[str, int, int, int]] = []
    seen: set[str] = set()
    for i, f in enumerate(fields):
        name = _attr(f, 'name', f'PointCloud2 field {i}')
        if not isinstance(name, str):
            text = f'PointCloud2 field {i} has a non-string name {name!r}'
            raise ConversionError(text)
        if name in seen:
            text = f'PointCloud2 declares field {name!r} twice'
            raise ConversionError(text)
        seen.add(name)
        offset, datatype, count = (_index(_attr(f, key, f'PointCloud2 field {name!r}'),
                                          f'PointCloud2 field {name!r} {key}')
                                   for key in ('offset', 'datatype', 'count'))
        layout.append((name, offset, datatype, count))
    return layout


def _cloud_is_bigendian(msg: PointCloud2) -> bool:
    value = _attr(msg, 'is_bigendian', 'PointCloud2')
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    flag = _index(value, 'PointCloud2 is_bigendian')
    if flag not in (0, 1):
        text = f'PointCloud2 is_bigendian must be a bool, got {value!r}'
        raise ConversionError(text)
    return bool(flag)


def cloud_to_array(msg: PointCloud2, fields: Sequence[str]) -> npt.NDArray[np.float64]:
    """``PointCloud2`` -> float64 ``(height*width, len(fields))`` in the order of ``fields``.

    Honours each field's offset and datatype, ``point_step``, ``row_step`` and
    ``is_bigendian``; extra fields are ignored. NaN rows are kept. The layout is
    checked first (module docstring, "Cloud layout rules"): a layout that does
    not add up raises :class:`ConversionError` naming the field or value, and
    no other exception type can escape.
    """
    layout = _cloud_field_layout(msg)
    by_name = {name: (offset, datatype, count) for name, offset, datatype, count in layout}
    missing = [name for name in fields if name not in by_name]
    if missing:
        have = [name for name, *_ in layout]
        msg_ = f'PointCloud2 lacks field(s) {missing}; it has {have}'
        raise ConversionError(msg_)
    for name in fields:
        _offset, datatype, count = by_name[name]
        if datatype not in _POINTFIELD_DTYPES:
            msg_ = f'PointCloud2 field {name!r} has unknown datatype {datatype}'
            raise ConversionError(msg_)
        if count != 1:
            msg_ = f'PointCloud2 field {name!r} has count {count}; only 1 is supported'
            raise ConversionError(msg_)

    point_step = _index(_attr(msg, 'point_step', 'PointCloud2'), 'PointCloud2 point_step')
    if point_step <= 0:
        msg_ = f'PointCloud2 point_step is {point_step}; it must be positive'
        raise ConversionError(msg_)
    if point_step > _INT32_MAX:  # numpy's itemsize limit (a C int)
        msg_ = f'PointCloud2 point_step {point_step} is over {_INT32_MAX} bytes'
        raise ConversionError(msg_)
    # Byte span [start, end) of every declared field whose datatype (so size) is known.
    spans: list[tuple[int, int, str]] = []
    for name, offset, datatype, count in layout:
        if datatype not in _POINTFIELD_DTYPES:
            continue  # an extra field of unknown type: its size is unknown, it is not read
        if offset < 0:
            msg_ = f'PointCloud2 field {name!r} has negative offset {offset}'
            raise ConversionError(msg_)
        if count < 0:
            msg_ = f'PointCloud2 field {name!r} has negative count {count}'
            raise ConversionError(msg_)
        size = np.dtype(_POINTFIELD_DTYPES[datatype]).itemsize * count
        kind = _POINTFIELD_NAMES[datatype] + ('' if count == 1 else f' x{count}')
        if offset + size > point_step:
            msg_ = (f'PointCloud2 field {name!r} ({kind}, {size} bytes at offset {offset}) ends '
                    f'at byte {offset + size}, beyond point_step {point_step}')
            raise ConversionError(msg_)
        if size > 0:
            spans.append((offset, offset + size, name))
    spans.sort()
    for (a0, a1, a), (b0, b1, b) in zip(spans, spans[1:], strict=False):
        if b0 < a1:
            msg_ = (f'PointCloud2 fields {a!r} (bytes {a0}..{a1 - 1}) and {b!r} '
                    f'(bytes {b0}..{b1 - 1}) overlap')
            raise ConversionError(msg_)

    height = _index(_attr(msg, 'height', 'PointCloud2'), 'PointCloud2 height')
    width = _index(_attr(msg, 'width', 'PointCloud2'), 'PointCloud2 width')
    row_step = _index(_attr(msg, 'row_step', 'PointCloud2'), 'PointCloud2 row_step')
    if height < 0 or width < 0:
        msg_ = f'PointCloud2 is {height}x{width}: height and width must be >= 0'
        raise ConversionError(msg_)
    n = height * width
    if n > MAX_CLOUD_POINTS:
        msg_ = (f'PointCloud2 has {height}x{width} = {n} points, more than the '
                f'{MAX_CLOUD_POINTS} accepted')
        raise ConversionError(msg_)
    order = '>' if _cloud_is_bigendian(msg) else '<'
    if n == 0:
        return np.empty((0, len(fields)), dtype=np.float64)
    if row_step < width * point_step:
        msg_ = (f'PointCloud2 row_step {row_step} is less than width*point_step = '
                f'{width}*{point_step} = {width * point_step}')
        raise ConversionError(msg_)
    try:
        raw = np.frombuffer(_attr(msg, 'data', 'PointCloud2'), dtype=np.uint8)
    except (TypeError, ValueError):
        msg_ = 'PointCloud2 data is not a byte buffer'
        raise ConversionError(msg_) from None
    need = (height - 1) * row_step + width * point_step
    if raw.size < need:
        msg_ = (f'PointCloud2 data has {raw.size} bytes, too few for {height}x{width} points '
                f'of {point_step} bytes (row_step {row_step}): needs {need}')
        raise ConversionError(msg_)

    # Validated: every requested field lies inside point_step, the strided view inside data.
    dtype = np.dtype({
        'names': list(fields),
        'formats': [order + _POINTFIELD_DTYPES[by_name[name][1]] for name in fields],
        'offsets': [by_name[name][0] for name in fields],
        'itemsize': point_step,
    })
    points = np.ndarray((height, width), dtype=dtype, buffer=raw, offset=0,
                        strides=(row_step, point_step))
    out = np.empty((n, len(fields)), dtype=np.float64)
    for i, name in enumerate(fields):
        out[:, i] = points[name].reshape(n)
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
    poses = _attr(msg, 'poses', 'path')
    if not _is_sequence(poses):
        text = f'path poses must be a sequence of PoseStamped, got {type(poses).__name__}'
        raise ConversionError(text)
    n = len(poses)
    out = np.zeros((n, 5), dtype=np.float64)
    for i, ps in enumerate(poses):

        def leaf(path: str, i: int = i, ps: PoseStamped = ps) -> float:
            return _float(_attr(ps, path, f'path pose {i}'), f'path pose {i} {path}')

        out[i, 0] = stamp_to_sec(_attr(ps, 'header.stamp', f'path pose {i}'))
        out[i, 1] = leaf('pose.position.x')
        out[i, 2] = leaf('pose.position.y')
        qx, qy, qz, qw = (leaf(f'pose.orientation.{c}') for c in 'xyzw')
        out[i, 3] = yaw_from_quaternion(qx, qy, qz, qw)
    if n >= 2:
        # Non-finite or huge inputs give NaN/inf speeds: reported, not raised (even with -W error).
        with np.errstate(all='ignore'):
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
    """``geometry_msgs/PoseStamped`` (RViz's goal tool) -> goal ``(x, y)`` [m] (NaN/inf kept)."""
    return (_float(_attr(msg, 'pose.position.x', 'goal'), 'goal x'),
            _float(_attr(msg, 'pose.position.y', 'goal'), 'goal y'))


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
    """``std_msgs/Float64MultiArray`` -> ``(power [W], energy [J])`` (NaN/inf kept)."""
    data = _attr(msg, 'data', 'power message')
    if not _is_sequence(data) or len(data) != 2:
        count = len(data) if _is_sequence(data) else type(data).__name__
        msg_ = f'power message must carry [power_W, energy_J], got {count} values'
        raise ConversionError(msg_)
    return _float(data[0], 'power'), _float(data[1], 'energy')

"""The simulator's per-tick messages as CDR bytes, without building rclpy message objects.

At 10 Hz of sim time the simulator node sends ``/clock``, ``/usv/odom``,
``/obstacles/tracks`` and ``/usv/power`` for every tick; as fast as the loop goes that is
thousands of messages per wall second, and building each as an rclpy message and then
serialising it costs more than the simulation. These encoders write the same bytes
directly: the little-endian CDR (XCDR1, encapsulation ``CDR_LE``) that
``rclpy.serialization.serialize_message`` writes for the message
:mod:`usv_interfaces_py.convert` would build from the same values
(``test/test_cdr.py`` checks them byte for byte and reads them back with ``rosbags``).
Publishers take the bytes as they are (``Publisher.publish(bytes)``), recorders too.

The planner node reads ``/usv/odom`` and ``/obstacles/tracks`` back the same way
(:func:`decode_odom`, :func:`decode_cloud`): bytes in exactly the layout these encoders
write (whoever wrote them) decode to the values ``rclpy``'s deserializer and
:mod:`usv_interfaces_py.convert` would give; anything else returns None, and the caller
takes the general path (``deserialize_message`` and ``convert``, with its checks and its
errors).

Layouts fixed here (alignment counted from the end of the 4-byte encapsulation header):

* ``builtin_interfaces/Time``: ``int32 sec, uint32 nanosec``;
* ``string``: ``uint32 length`` (with the NUL), the bytes, a NUL;
* ``float64`` fields aligned to 8, padding bytes zero.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import numpy.typing as npt

from .convert import MAX_CLOUD_POINTS, cloud_rows, yaw_from_quaternion
from .topics import POWER_LAYOUT_LABEL
from .tracks import TRACK_FIELDS

__all__ = ['clock_cdr', 'cloud_cdr', 'decode_cloud', 'decode_odom', 'decode_tracks', 'odom_cdr',
           'power_cdr', 'tracks_cdr']

_HEADER = b'\x00\x01\x00\x00'  # CDR_LE, options 0
_NS = 1_000_000_000


def _stamp(t_ns: int) -> tuple[int, int]:
    sec, nsec = divmod(int(t_ns), _NS)
    return sec, nsec


class _Writer:
    """Appends CDR fields to a buffer, aligning as XCDR1 does (offsets after the header)."""

    def __init__(self) -> None:
        self.buf = bytearray(_HEADER)

    def align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += b'\x00' * pad

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack('<I', v)

    def string(self, s: str) -> None:
        raw = s.encode()
        self.u32(len(raw) + 1)
        self.buf += raw + b'\x00'

    def header(self, t_ns: int, frame_id: str) -> None:
        self.align(4)
        self.buf += struct.pack('<iI', *_stamp(t_ns))
        self.string(frame_id)

    def doubles(self, values: tuple[float, ...] | list[float]) -> None:
        self.align(8)
        self.buf += struct.pack(f'<{len(values)}d', *values)


def clock_cdr(t_ns: int) -> bytes:
    """``rosgraph_msgs/Clock`` at ``t_ns`` [ns]."""
    return _HEADER + struct.pack('<iI', *_stamp(t_ns))


class _OdomTemplate:
    """An Odometry's bytes with the frames fixed: the stamp and 13 doubles packed in place."""

    def __init__(self, frame_id: str, child_frame_id: str) -> None:
        w = _Writer()
        w.header(0, frame_id)
        w.string(child_frame_id)
        w.align(8)
        self.pose_at = len(w.buf)
        w.doubles([0.0] * (7 + 36 + 6 + 36))  # pose, its covariance, twist, its covariance
        self.twist_at = self.pose_at + 8 * (7 + 36)
        self.buf = w.buf


_ODOM: dict[tuple[str, str], _OdomTemplate] = {}


def odom_cdr(state: npt.ArrayLike, t_ns: int, *, frame_id: str, child_frame_id: str) -> bytes:
    """``nav_msgs/Odometry`` of state ``[x, y, yaw, u, v, r]`` (covariances zero), as
    :func:`usv_interfaces_py.convert.array_to_odom` builds it."""
    s = np.asarray(state, dtype=np.float64).reshape(-1)
    if s.shape != (6,):
        msg = f'state must have 6 elements [x, y, yaw, u, v, r], got shape {np.shape(state)}'
        raise ValueError(msg)
    tpl = _ODOM.get((frame_id, child_frame_id))
    if tpl is None:
        tpl = _ODOM[(frame_id, child_frame_id)] = _OdomTemplate(frame_id, child_frame_id)
    buf = bytearray(tpl.buf)
    struct.pack_into('<iI', buf, 4, *_stamp(t_ns))
    half = 0.5 * float(s[2])
    struct.pack_into('<7d', buf, tpl.pose_at, float(s[0]), float(s[1]), 0.0,
                     0.0, 0.0, math.sin(half), math.cos(half))
    struct.pack_into('<6d', buf, tpl.twist_at, float(s[3]), float(s[4]), 0.0,
                     0.0, 0.0, float(s[5]))
    return bytes(buf)


def cloud_cdr(rows: npt.ArrayLike, fields: tuple[str, ...], t_ns: int, *,
              frame_id: str) -> bytes:
    """``sensor_msgs/PointCloud2`` of ``rows (n, len(fields))``, unorganised little-endian
    FLOAT32, as :func:`usv_interfaces_py.convert.array_to_cloud` builds it."""
    arr = cloud_rows(rows, fields)  # (ConversionError, a ValueError, for a wrong shape)
    n = arr.shape[0]
    step = 4 * len(fields)
    key = (fields, frame_id)
    prefix = _CLOUD.get(key)
    if prefix is None:  # the header (stamp 0), height, and the field list: fixed per layout
        w = _Writer()
        w.header(0, frame_id)
        w.u32(1)  # height
        width_at = len(w.buf)
        w.u32(0)  # width, packed per message
        w.u32(len(fields))
        for i, name in enumerate(fields):  # sensor_msgs/PointField: name, offset, FLOAT32, 1
            w.string(name)
            w.u32(4 * i)
            w.buf += b'\x07'
            w.u32(1)
        w.buf += b'\x00'  # is_bigendian, then 3 bytes of padding to point_step
        w.align(4)
        prefix = _CLOUD[key] = (bytes(w.buf), width_at)
    head, width_at = prefix
    buf = bytearray(head)
    struct.pack_into('<iI', buf, 4, *_stamp(t_ns))
    struct.pack_into('<I', buf, width_at, n)
    buf += struct.pack('<3I', step, step * n, step * n)  # point_step, row_step, len(data)
    buf += arr.astype('<f4').tobytes()
    buf += b'\x01' if bool(np.isfinite(arr).all()) else b'\x00'  # is_dense
    return bytes(buf)


_CLOUD: dict[tuple[tuple[str, ...], str], tuple[bytes, int]] = {}


def tracks_cdr(tracks: npt.ArrayLike, t_ns: int, *, frame_id: str) -> bytes:
    """Vessel tracks ``(n, 7)`` as :func:`usv_interfaces_py.convert.tracks_to_cloud`."""
    return cloud_cdr(tracks, TRACK_FIELDS, t_ns, frame_id=frame_id)


def _power_prefix() -> bytes:
    w = _Writer()
    w.u32(1)  # layout.dim: one MultiArrayDimension
    w.string(POWER_LAYOUT_LABEL)
    w.u32(2)  # size
    w.u32(2)  # stride
    w.u32(0)  # layout.data_offset
    w.u32(2)  # data: float64[2]
    w.align(8)
    return bytes(w.buf)


_POWER_PREFIX = _power_prefix()  # the layout and the data's length: all but the two values


def power_cdr(power: float, energy: float) -> bytes:
    """``std_msgs/Float64MultiArray`` ``[power W, energy J]`` with its one labelled
    dimension, as :func:`usv_interfaces_py.convert.power_to_msg` builds it."""
    return _POWER_PREFIX + struct.pack('<2d', float(power), float(energy))


# --- reading -------------------------------------------------------------------------
def _align(off: int, n: int) -> int:
    """``off`` moved on to the next multiple of ``n`` counted after the 4-byte header."""
    return off + (-(off - 4) % n)


def _string_at(data: bytes, off: int) -> tuple[str, int]:
    """The CDR string at ``off`` (aligned to 4 first) and the offset after it; raises
    ValueError when it does not fit or lacks its NUL."""
    off = _align(off, 4)
    (n,) = struct.unpack_from('<I', data, off)
    off += 4
    end = off + n
    if n == 0 or end > len(data) or data[end - 1] != 0:
        raise ValueError('not a CDR string')
    return data[off:end - 1].decode(), end


def decode_odom(data: bytes) -> tuple[float, str, npt.NDArray[np.float64]] | None:
    """``(stamp [s], frame_id, state [x, y, yaw, u, v, r])`` of a ``nav_msgs/Odometry`` in
    little-endian CDR, as ``convert.stamp_to_sec`` and ``convert.odom_to_array`` read the
    deserialised message; None for any other encoding or a length that does not add up."""
    try:
        if data[:2] != _HEADER[:2]:
            return None
        sec, nsec = struct.unpack_from('<iI', data, 4)
        frame, off = _string_at(data, 12)
        _child, off = _string_at(data, off)
        off = _align(off, 8)
        if not 0 <= len(data) - (off + 8 * (7 + 36 + 6 + 36)) <= 3:  # (wire padding)
            return None
        px, py, _pz, qx, qy, qz, qw = struct.unpack_from('<7d', data, off)
        lx, ly, _lz, _ax, _ay, az = struct.unpack_from('<6d', data, off + 8 * (7 + 36))
    except (struct.error, ValueError):  # (UnicodeDecodeError is a ValueError)
        return None
    state = np.array([px, py, yaw_from_quaternion(qx, qy, qz, qw), lx, ly, az],
                     dtype=np.float64)
    return sec + nsec / _NS, frame, state


def decode_cloud(data: bytes, fields: tuple[str, ...]
                 ) -> tuple[float, str, npt.NDArray[np.float64]] | None:
    """``(stamp [s], frame_id, rows (n, len(fields)))`` of a ``sensor_msgs/PointCloud2`` in
    little-endian CDR laid out exactly as :func:`cloud_cdr` writes it (one row, ``fields``
    in order as FLOAT32 at offsets 0, 4, ..., little-endian, packed), as
    ``convert.cloud_to_array`` reads it; None for anything else (the general path decides)."""
    try:
        if data[:2] != _HEADER[:2]:
            return None
        sec, nsec = struct.unpack_from('<iI', data, 4)
        frame, off = _string_at(data, 12)
        off = _align(off, 4)
        height, width, n_fields = struct.unpack_from('<3I', data, off)
        off += 12
        if height != 1 or n_fields != len(fields) or width > MAX_CLOUD_POINTS:
            return None
        for i, name in enumerate(fields):
            got, off = _string_at(data, off)
            off = _align(off, 4)
            (offset,) = struct.unpack_from('<I', data, off)
            datatype = data[off + 4]
            off = _align(off + 5, 4)
            (count,) = struct.unpack_from('<I', data, off)
            off += 4
            if got != name or offset != 4 * i or datatype != 7 or count != 1:
                return None
        if data[off] != 0:  # big-endian
            return None
        off = _align(off + 1, 4)
        step, row_step, size = struct.unpack_from('<3I', data, off)
        off += 12
        # (a payload off the wire is padded to a multiple of 4 bytes)
        if step != 4 * len(fields) or row_step != step * width or size != row_step \
                or not 0 <= len(data) - (off + size + 1) <= 3:
            return None
        rows = np.frombuffer(data, dtype='<f4', count=width * len(fields), offset=off)
    except (struct.error, ValueError, IndexError):
        return None
    return sec + nsec / _NS, frame, rows.reshape(width, len(fields)).astype(np.float64)


def decode_tracks(data: bytes) -> tuple[float, str, npt.NDArray[np.float64]] | None:
    """Vessel tracks ``(n, 7)`` as :func:`decode_cloud` reads them (the inverse of
    :func:`tracks_cdr`; None: take the general path)."""
    return decode_cloud(data, TRACK_FIELDS)

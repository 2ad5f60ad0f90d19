"""Fuzzing the message -> numpy readers of usv_interfaces_py.convert (hypothesis).

A hostile ``PointCloud2`` (layout that does not add up, random bytes) must come back as a
float64 ``(height*width, k)`` array or raise ``ConversionError`` -- never anything else
(SPEC §4: conversion fails closed). A valid random layout (fields in random order, random
datatypes, padding, byte order, row padding) must read back exactly what was packed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry, Path
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Float64MultiArray

from usv_interfaces_py import convert as cv
from usv_interfaces_py.errors import ConversionError

SETTINGS = settings(max_examples=300, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

_NP = {PointField.INT8: 'i1', PointField.UINT8: 'u1', PointField.INT16: 'i2',
       PointField.UINT16: 'u2', PointField.INT32: 'i4', PointField.UINT32: 'u4',
       PointField.FLOAT32: 'f4', PointField.FLOAT64: 'f8'}
READERS = [(cv.cloud_to_tracks, cv.TRACK_FIELDS), (cv.cloud_to_static, cv.STATIC_FIELDS)]
U32 = 2**32 - 1


def _field(name, offset, datatype, count=1):
    return PointField(name=name, offset=offset, datatype=datatype, count=count)


def _tracks_fields(datatypes=None, offsets=None):
    datatypes = datatypes or [PointField.FLOAT32] * 7
    offsets = offsets or [4 * i for i in range(7)]
    return [_field(n, o, d) for n, o, d in zip(cv.TRACK_FIELDS, offsets, datatypes, strict=True)]


def _assert_fails_closed(msg):
    for reader, names in READERS:
        try:
            out = reader(msg)
        except ConversionError as exc:
            assert str(exc) and '\n' not in str(exc)
            continue
        assert isinstance(out, np.ndarray) and out.dtype == np.float64
        assert out.shape == (msg.height * msg.width, len(names))


# --- strategies ----------------------------------------------------------------------
names = st.one_of(st.sampled_from(cv.TRACK_FIELDS + ('radius', 'intensity', 'rgb', '')),
                  st.text(max_size=4))
random_field = st.builds(_field, names, st.one_of(st.integers(0, 72), st.integers(0, U32)),
                         st.one_of(st.integers(0, 9), st.integers(0, 255)),
                         st.one_of(st.just(1), st.integers(0, 4), st.integers(0, U32)))


# --- valid clouds: values read back ---------------------------------------------------
def _values(datatype):
    kind = np.dtype(_NP[datatype])
    if kind.kind == 'f':
        return st.floats(width=8 * kind.itemsize)
    info = np.iinfo(kind)
    return st.integers(int(info.min), int(info.max))


@st.composite
def valid_clouds(draw):
    """A consistent layout with random values; returns (msg, expected tracks, expected static)."""
    extra = draw(st.lists(st.sampled_from(['intensity', 'ring', 'rgb', 't', 'z']), unique=True,
                          max_size=3))
    order = draw(st.permutations(list(cv.TRACK_FIELDS) + ['radius'] + extra))
    datatypes = {n: draw(st.sampled_from(sorted(_NP))) for n in order}
    offsets, pos = {}, 0
    for n in order:
        pos += draw(st.integers(0, 5))  # padding before each field (unaligned on purpose)
        offsets[n] = pos
        pos += np.dtype(_NP[datatypes[n]]).itemsize
    point_step = pos + draw(st.integers(0, 6))
    height, width = draw(st.integers(1, 3)), draw(st.integers(0, 5))
    row_step = width * point_step + draw(st.sampled_from([0, 0, 3, 16]))
    order_char = '>' if (big := draw(st.booleans())) else '<'
    dtype = np.dtype({'names': order, 'formats': [order_char + _NP[datatypes[n]] for n in order],
                      'offsets': [offsets[n] for n in order], 'itemsize': point_step})
    n = height * width
    packed = np.zeros(n, dtype=dtype)
    for name in order:
        packed[name] = draw(st.lists(_values(datatypes[name]), min_size=n, max_size=n))
    flat = packed.tobytes()
    row_pad = row_step - width * point_step
    data = b''.join(flat[r * width * point_step:(r + 1) * width * point_step]
                    + bytes(draw(st.binary(min_size=row_pad, max_size=row_pad)))
                    for r in range(height))
    if draw(st.booleans()):
        data += draw(st.binary(max_size=8))  # trailing bytes are ignored
    msg = PointCloud2(height=height, width=width, is_bigendian=big, point_step=point_step,
                      row_step=row_step, data=data, is_dense=False,
                      fields=[_field(nm, offsets[nm], datatypes[nm]) for nm in order])

    def expect(names_):
        return np.column_stack([packed[nm].astype(np.float64) for nm in names_]).reshape(
            n, len(names_))

    return msg, expect(cv.TRACK_FIELDS), expect(cv.STATIC_FIELDS)


@SETTINGS
@given(valid_clouds(), st.booleans())
def test_valid_cloud_reads_back_what_was_packed(case, over_cdr):
    msg, tracks, static = case
    if over_cdr:
        msg = deserialize_message(serialize_message(msg), PointCloud2)
    out = cv.cloud_to_tracks(msg)
    assert out.dtype == np.float64 and out.shape == tracks.shape
    np.testing.assert_array_equal(out, tracks)
    np.testing.assert_array_equal(cv.cloud_to_static(msg), static)


# --- hostile clouds: any layout -------------------------------------------------------
@st.composite
def wild_clouds(draw):
    """Anything the wire can carry: random fields, steps, sizes and bytes."""
    fields = draw(st.one_of(st.lists(random_field, max_size=10),
                            st.lists(random_field, max_size=10, unique_by=lambda f: f.name)))
    if draw(st.booleans()):  # often carry the required names, to get past the first check
        required = draw(st.sampled_from([cv.TRACK_FIELDS, cv.STATIC_FIELDS]))
        fields = [f for f in fields if f.name not in required]
        fields += [_field(n, draw(st.integers(0, 72)), draw(st.integers(0, 9)),
                          draw(st.sampled_from([1, 1, 1, 0, 2]))) for n in required]
        fields = draw(st.permutations(fields))
    small = st.integers(0, 96)
    return PointCloud2(
        height=draw(st.one_of(st.integers(0, 4), st.integers(0, U32))),
        width=draw(st.one_of(st.integers(0, 8), st.integers(0, U32))),
        fields=fields,
        is_bigendian=draw(st.booleans()),
        point_step=draw(st.one_of(small, st.integers(0, U32))),
        row_step=draw(st.one_of(st.integers(0, 400), st.integers(0, U32))),
        data=draw(st.binary(max_size=1024)),
        is_dense=draw(st.booleans()))


@st.composite
def mutated_clouds(draw):
    """A valid cloud with one to three things broken (or not): reaches the deeper checks."""
    msg = draw(valid_clouds())[0]
    for _ in range(draw(st.integers(1, 3))):
        what = draw(st.sampled_from(['point_step', 'row_step', 'height', 'width', 'data',
                                     'offset', 'datatype', 'count', 'duplicate', 'extra']))
        fields = list(msg.fields)
        i = draw(st.integers(0, len(fields) - 1))
        f = fields[i]
        if what == 'point_step':
            msg.point_step = draw(st.integers(0, 2 * msg.point_step + 8))
        elif what == 'row_step':
            msg.row_step = draw(st.one_of(st.integers(0, 2 * msg.row_step + 8),
                                          st.integers(0, U32)))
        elif what in ('height', 'width'):
            setattr(msg, what, draw(st.one_of(st.integers(0, 6), st.integers(0, U32))))
        elif what == 'data':
            data = bytes(msg.data)
            msg.data = data[:draw(st.integers(0, len(data)))] + draw(st.binary(max_size=40))
        elif what == 'offset':
            fields[i] = _field(f.name, draw(st.integers(0, msg.point_step + 8)), f.datatype)
        elif what == 'datatype':
            fields[i] = _field(f.name, f.offset, draw(st.integers(0, 10)))
        elif what == 'count':
            fields[i] = _field(f.name, f.offset, f.datatype, draw(st.integers(0, 3)))
        elif what == 'duplicate':
            fields.append(_field(f.name, f.offset, f.datatype))
        else:
            fields.append(_field('extra', draw(st.integers(0, msg.point_step + 8)),
                                 draw(st.integers(0, 10)), draw(st.integers(0, 3))))
        msg.fields = fields
    return msg


def random_clouds():
    return st.one_of(wild_clouds(), mutated_clouds())


@SETTINGS
@given(random_clouds())
def test_random_cloud_returns_array_or_conversion_error(msg):
    _assert_fails_closed(msg)


# --- regressions: the crash layouts of the hostile tester -----------------------------
def _cloud(fields, point_step, width=2, height=1, row_step=None, data=None):
    row_step = width * point_step if row_step is None else row_step
    size = max(0, (height - 1) * row_step + width * point_step)
    return PointCloud2(height=height, width=width, fields=fields, point_step=point_step,
                       row_step=row_step, data=bytes(size) if data is None else data)


@pytest.mark.parametrize(('msg', 'match'), [
    pytest.param(_cloud(_tracks_fields(), 0), r'point_step is 0', id='point_step-0'),
    pytest.param(_cloud(_tracks_fields(), 20),
                 r"field 'beam' \(FLOAT32, 4 bytes at offset 20\) ends at byte 24, beyond "
                 r'point_step 20', id='point_step-smaller-than-fields'),
    pytest.param(_cloud(_tracks_fields(offsets=[0, 4, 8, 12, 16, 20, 40]), 28),
                 r"field 'id' \(FLOAT32, 4 bytes at offset 40\) ends at byte 44, beyond "
                 r'point_step 28', id='offset-beyond-point_step'),
    pytest.param(_cloud(_tracks_fields([PointField.FLOAT32] * 6 + [PointField.FLOAT64]), 28),
                 r"field 'id' \(FLOAT64, 8 bytes at offset 24\) ends at byte 32, beyond "
                 r'point_step 28', id='float64-id-past-point_step'),
    pytest.param(_cloud(_tracks_fields([PointField.FLOAT64] + [PointField.FLOAT32] * 6), 28),
                 r"fields 'x' \(bytes 0..7\) and 'y' \(bytes 4..7\) overlap",
                 id='overlapping-float64-x'),
])
def test_crash_layouts_raise_conversion_error(msg, match):
    with pytest.raises(ConversionError, match=match):
        cv.cloud_to_tracks(msg)


def test_overlap_of_fields_not_read_is_refused():
    fields = _tracks_fields() + [_field('rgb', 28, PointField.UINT32),
                                 _field('rgba', 30, PointField.UINT32)]
    with pytest.raises(ConversionError, match=r"'rgb' .* and 'rgba' .* overlap"):
        cv.cloud_to_tracks(_cloud(fields, 36))


def test_unknown_datatype_of_a_field_not_read_is_ignored():
    fields = _tracks_fields() + [_field('blob', 28, 42, count=5)]
    assert cv.cloud_to_tracks(_cloud(fields, 28)).shape == (2, 7)


@pytest.mark.parametrize(('msg', 'match'), [
    pytest.param(_cloud(_tracks_fields() + [_field('x', 28, PointField.FLOAT32)], 32),
                 r"declares field 'x' twice", id='duplicate-name'),
    pytest.param(_cloud(_tracks_fields([9] + [PointField.FLOAT32] * 6), 28),
                 r"field 'x' has unknown datatype 9", id='unknown-datatype'),
    pytest.param(_cloud([_field(n, 4 * i, PointField.FLOAT32, count=2 if n == 'y' else 1)
                         for i, n in enumerate(cv.TRACK_FIELDS)], 28),
                 r"field 'y' has count 2", id='count-2'),
    pytest.param(_cloud(_tracks_fields(), 28, height=2, width=3, row_step=80),
                 r'row_step 80 is less than width\*point_step = 3\*28 = 84', id='row_step-short'),
    pytest.param(_cloud(_tracks_fields(), 28, row_step=0), r'row_step 0 is less than',
                 id='row_step-short-height-1'),
    pytest.param(_cloud(_tracks_fields(), 28, data=bytes(55)),
                 r'data has 55 bytes, too few .* needs 56', id='data-short'),
    pytest.param(_cloud(_tracks_fields(), 28, height=2, width=3, row_step=92, data=bytes(175)),
                 r'data has 175 bytes, too few .* needs 176', id='data-short-organised'),
    pytest.param(_cloud(_tracks_fields(), 28, height=1001, width=1000, row_step=28000, data=b''),
                 r'1001x1000 = 1001000 points, more than the 1000000', id='too-many-points'),
    pytest.param(_cloud(_tracks_fields(), 2**31, width=0), r'point_step 2147483648 is over',
                 id='point_step-huge'),
])
def test_bad_layouts_name_the_problem(msg, match):
    with pytest.raises(ConversionError, match=match):
        cv.cloud_to_tracks(msg)


def test_row_step_of_a_single_row_may_exceed_the_data():
    """height 1: row_step only has to be >= width*point_step; it addresses no second row."""
    tracks = np.arange(14.0).reshape(2, 7)
    msg = cv.tracks_to_cloud(tracks, cv.sec_to_stamp(0))
    msg.row_step = 2**32 - 1
    np.testing.assert_array_equal(cv.cloud_to_tracks(msg), tracks)
    msg.height = 2  # now it does address a second row, far past the data
    with pytest.raises(ConversionError, match='too few'):
        cv.cloud_to_tracks(msg)


def test_empty_cloud_still_checks_its_fields():
    assert cv.cloud_to_tracks(_cloud(_tracks_fields(), 28, width=0)).shape == (0, 7)
    with pytest.raises(ConversionError, match='overlap'):
        cv.cloud_to_tracks(_cloud(_tracks_fields(offsets=[0] * 7), 28, width=0))


def test_nan_rows_and_payloads_are_kept():
    msg = cv.tracks_to_cloud(np.full((2, 7), np.nan), cv.sec_to_stamp(0))
    assert np.isnan(cv.cloud_to_tracks(msg)).all()
    msg.data = b'\xff' * len(msg.data)  # NaN with a payload, all bits set
    out = cv.cloud_to_tracks(msg)
    assert out.shape == (2, 7) and np.isnan(out).all()
    assert not cv.finite_rows(out).any()


def test_unchecked_message_fields_raise_conversion_error():
    """Messages built in Python skip the field type checks (ROS_PYTHON_CHECK_FIELDS unset)."""
    msg = _cloud(_tracks_fields(), 28)
    msg.point_step = 28.0
    with pytest.raises(ConversionError, match='point_step must be an integer'):
        cv.cloud_to_tracks(msg)
    msg = _cloud(_tracks_fields(), 28)
    msg.fields = msg.fields + ['z']
    with pytest.raises(ConversionError, match="field 7 has no 'name'"):
        cv.cloud_to_tracks(msg)
    with pytest.raises(ConversionError, match="PointCloud2 has no 'fields'"):
        cv.cloud_to_tracks(Odometry())


# --- the other readers ----------------------------------------------------------------
odd = st.one_of(st.floats(), st.sampled_from([math.inf, -math.inf, math.nan, 1e308, -0.0]))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(0, U32), odd, odd,
                          odd, odd), max_size=6))
def test_path_with_odd_stamps_and_values(poses):
    msg = Path()
    for sec, nanosec, x, y, qz, qw in poses:
        ps = PoseStamped()
        ps.header.stamp = Time(sec=sec, nanosec=nanosec)
        ps.pose.position.x, ps.pose.position.y = x, y
        ps.pose.orientation.z, ps.pose.orientation.w = qz, qw
        msg.poses.append(ps)
    out = cv.path_to_array(msg)
    assert out.shape == (len(poses), 5) and out.dtype == np.float64
    for row, (sec, nanosec, *_rest) in zip(out, poses, strict=True):
        assert row[0] == sec + nanosec / 1e9  # a non-normalised nanosec is added as it is


@settings(max_examples=100, deadline=None)
@given(st.lists(odd, min_size=10, max_size=10))
def test_odom_goal_power_with_odd_values(v):
    odom = Odometry()
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    p.x, p.y, q.x, q.y, q.z, q.w = v[:6]
    odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.angular.z = v[6:9]
    out = cv.odom_to_array(odom)
    assert out.shape == (6,) and out.dtype == np.float64
    goal = PoseStamped()
    goal.pose.position.x, goal.pose.position.y = v[0], v[1]
    assert len(cv.pose_stamped_to_goal(goal)) == 2
    assert len(cv.msg_to_power(Float64MultiArray(data=v[:2]))) == 2
    with pytest.raises(ConversionError, match='got 3 values'):
        cv.msg_to_power(Float64MultiArray(data=v[:3]))


def test_other_readers_with_wrong_objects():
    # readers duck-type (rosbags and mcap_ros2 decode to their own classes): a missing
    # field is the error
    with pytest.raises(ConversionError, match="odometry has no 'pose.pose"):
        cv.odom_to_array(PoseStamped())
    with pytest.raises(ConversionError, match="has no 'poses'"):
        cv.path_to_array(Odometry())
    with pytest.raises(ConversionError, match="has no 'pose"):
        cv.pose_stamped_to_goal(None)
    odom = Odometry()
    odom.pose.pose.position.x = 'far'  # unchecked assignment
    with pytest.raises(ConversionError, match='position.x must be a number'):
        cv.odom_to_array(odom)
    path = Path()
    path.poses = [PoseStamped()]
    path.poses[0].header.stamp.sec = None
    with pytest.raises(ConversionError, match='stamp sec must be an integer'):
        cv.path_to_array(path)
    with pytest.raises(ConversionError, match="has no 'data'"):
        cv.msg_to_power([1.0, 2.0])

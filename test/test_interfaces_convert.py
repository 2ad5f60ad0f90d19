"""Round trips array -> message -> array for usv_interfaces_py.convert (no rclpy.init needed)."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import PointCloud2, PointField

from usv_interfaces_py import convert as cv
from usv_interfaces_py import topics
from usv_interfaces_py.errors import ConversionError


def cdr_round_trip(msg):
    """What a subscriber sees: serialise to CDR and back."""
    return deserialize_message(serialize_message(msg), type(msg))


# --- time ------------------------------------------------------------------------------
@pytest.mark.parametrize('t', [0.0, 1e-9, 0.1, 1.5, 2.999999999, 12345.678901234,
                               1.7e9 + 0.123456789, -0.25, -3.0])
def test_sec_stamp_round_trip(t):
    stamp = cv.sec_to_stamp(t)
    assert 0 <= stamp.nanosec < 1_000_000_000
    back = cv.stamp_to_sec(stamp)
    assert abs(back - t) <= 0.5e-9 + 2 * math.ulp(t)


def test_stamp_ns_exact():
    for ns in [0, 1, 999_999_999, 1_000_000_000, 1_700_000_000_123_456_789, -1]:
        assert cv.stamp_to_ns(cv.ns_to_stamp(ns)) == ns
    stamp = cv.sec_to_stamp(0.9999999999)  # rounds up into the next second
    assert (stamp.sec, stamp.nanosec) == (1, 0)


def test_sec_to_stamp_rejects_nan():
    with pytest.raises(ConversionError):
        cv.sec_to_stamp(float('nan'))


# --- odometry --------------------------------------------------------------------------
@pytest.mark.parametrize('yaw', [0.0, 0.3, -2.0, math.pi - 1e-6, -math.pi + 1e-6])
def test_odom_round_trip(yaw):
    state = np.array([12.5, -3.25, yaw, 4.9, -0.3, 0.05])
    msg = cdr_round_trip(cv.array_to_odom(state, cv.sec_to_stamp(2.5)))
    assert msg.header.frame_id == topics.MAP_FRAME
    assert msg.child_frame_id == topics.BASE_FRAME
    np.testing.assert_allclose(cv.odom_to_array(msg), state, rtol=0, atol=1e-12)


def test_odom_bad_shape():
    with pytest.raises(ConversionError, match='6 elements'):
        cv.array_to_odom([1.0, 2.0], cv.sec_to_stamp(0))


# --- point clouds ----------------------------------------------------------------------
def _tracks(n, seed=0):
    rng = np.random.default_rng(seed)
    arr = rng.uniform(-500, 500, size=(n, 7)).astype(np.float32).astype(np.float64)
    arr[:, 6] = np.arange(n)
    return arr


@pytest.mark.parametrize('n', [0, 1, 5, 200])
def test_tracks_round_trip(n):
    tracks = _tracks(n)
    msg = cdr_round_trip(cv.tracks_to_cloud(tracks, cv.sec_to_stamp(1.0)))
    assert msg.width == n and msg.height == 1
    assert [f.name for f in msg.fields] == list(cv.TRACK_FIELDS)
    assert all(f.datatype == PointField.FLOAT32 for f in msg.fields)
    assert msg.point_step == 28 and msg.row_step == 28 * n and len(msg.data) == 28 * n
    assert msg.is_dense
    out = cv.cloud_to_tracks(msg)
    assert out.shape == (n, 7) and out.dtype == np.float64
    np.testing.assert_array_equal(out, tracks)


@pytest.mark.parametrize('n', [0, 3])
def test_static_round_trip(n):
    static = np.array([[10.0, 20.0, 5.0], [-7.5, 3.25, 1.5], [0.0, 0.0, 100.0]])[:n]
    msg = cdr_round_trip(cv.static_to_cloud(static, cv.sec_to_stamp(0)))
    assert [f.name for f in msg.fields] == ['x', 'y', 'radius']
    np.testing.assert_array_equal(cv.cloud_to_static(msg), static.reshape(n, 3))


def test_nan_rows_are_returned_and_flagged():
    tracks = _tracks(3)
    tracks[1, 2] = np.nan
    msg = cv.tracks_to_cloud(tracks, cv.sec_to_stamp(0))
    assert not msg.is_dense
    out = cv.cloud_to_tracks(msg)
    assert out.shape == (3, 7) and np.isnan(out[1, 2])
    mask = cv.finite_rows(out)
    np.testing.assert_array_equal(mask, [True, False, True])
    np.testing.assert_array_equal(out[mask], tracks[[0, 2]])


def test_foreign_cloud_layout():
    """A tracker's cloud: big-endian, padded, extra field, UINT32 id, FLOAT64 beam."""
    fields = [
        PointField(name='id', offset=0, datatype=PointField.UINT32, count=1),
        PointField(name='x', offset=4, datatype=PointField.FLOAT32, count=1),
        PointField(name='y', offset=8, datatype=PointField.FLOAT32, count=1),
        PointField(name='intensity', offset=12, datatype=PointField.FLOAT32, count=1),
        PointField(name='vx', offset=16, datatype=PointField.FLOAT32, count=1),
        PointField(name='vy', offset=20, datatype=PointField.FLOAT32, count=1),
        PointField(name='length', offset=24, datatype=PointField.FLOAT32, count=1),
        PointField(name='beam', offset=28, datatype=PointField.FLOAT64, count=1),
    ]
    rows = [(7, 1.5, 2.5, 9.0, 0.5, -0.5, 30.0, 8.25), (4_000_000_000, -1.0, 0.0, 0.0, 3.0, 4.0,
                                                         120.0, 20.5)]
    point_step = 40  # 36 bytes of fields + 4 padding
    data = b''.join(struct.pack('>Iffffffd', *r) + b'\0' * 4 for r in rows)
    msg = PointCloud2(height=1, width=2, fields=fields, is_bigendian=True, point_step=point_step,
                      row_step=point_step * 2, data=data, is_dense=True)
    out = cv.cloud_to_tracks(msg)
    expected = [[1.5, 2.5, 0.5, -0.5, 30.0, 8.25, 7], [-1.0, 0.0, 3.0, 4.0, 120.0, 20.5, 4e9]]
    np.testing.assert_array_equal(out, expected)


def test_organised_cloud_with_row_padding():
    tracks = _tracks(6)
    flat = cv.tracks_to_cloud(tracks, cv.sec_to_stamp(0))
    raw = bytes(flat.data)
    pad = b'\xff' * 8
    flat.height, flat.width = 2, 3
    flat.row_step = 3 * 28 + 8
    flat.data = raw[:84] + pad + raw[84:] + pad
    np.testing.assert_array_equal(cv.cloud_to_tracks(flat), tracks)


def test_cloud_missing_field_error():
    msg = cv.static_to_cloud(np.zeros((1, 3)), cv.sec_to_stamp(0))
    with pytest.raises(ConversionError, match=r"lacks field\(s\) \['vx'"):
        cv.cloud_to_tracks(msg)


def test_cloud_wrong_columns():
    with pytest.raises(ConversionError, match=r'\(n, 7\)'):
        cv.tracks_to_cloud(np.zeros((2, 3)), cv.sec_to_stamp(0))


# --- path ------------------------------------------------------------------------------
def _path_rows():
    # t, x, y, heading, speed: consistent speeds (segment length / dt), including a stop.
    pts = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 0.0], [10.0, 5.0], [12.5, 5.0]])
    t = np.array([0.0, 1.0, 3.5, 3.5 + math.hypot(5, 5) / 7.5, 3.5 + math.hypot(5, 5) / 7.5 + 1.0])
    heading = np.array([0.0, 0.0, 0.0, math.pi / 4, 0.0])
    speed = np.array([5.0, 5.0, 0.0, 7.5, 2.5])
    return np.column_stack([t, pts, heading, speed])


def test_path_round_trip():
    rows = _path_rows()
    msg = cdr_round_trip(cv.array_to_path(rows))
    assert msg.header.frame_id == 'map' and len(msg.poses) == len(rows)
    out = cv.path_to_array(msg)
    np.testing.assert_allclose(out[:, 0], rows[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(out[:, 1:3], rows[:, 1:3])
    np.testing.assert_allclose(out[:, 3], rows[:, 3], atol=1e-12)
    np.testing.assert_allclose(out[:, 4], rows[:, 4], rtol=1e-8)


def test_path_time_exact_for_nanosecond_times():
    t = np.array([0, 1, 1_000_000_001, 123_456_789_012]) / 1e9
    rows = np.column_stack([t, np.arange(4.0), np.zeros(4), np.zeros(4), np.zeros(4)])
    out = cv.path_to_array(cv.array_to_path(rows))
    np.testing.assert_array_equal(out[:, 0], t)


def test_path_edge_cases():
    assert cv.path_to_array(cv.array_to_path(np.empty((0, 5)))).shape == (0, 5)
    one = cv.path_to_array(cv.array_to_path([[2.0, 1.0, 1.0, 0.5, 9.0]]))
    assert one[0, 4] == 0.0  # speed is not on the wire; a single pose has none
    jump = cv.path_to_array(cv.array_to_path([[0, 0, 0, 0, 0], [0, 1, 0, 0, 0]]))
    assert np.isnan(jump[1, 4])  # moved in zero time: reported, not hidden


# --- goal, power, diagnostics ----------------------------------------------------------
def test_goal_round_trip():
    msg = cdr_round_trip(cv.goal_to_pose_stamped(150.0, -20.5, cv.sec_to_stamp(3)))
    assert msg.header.frame_id == 'map'
    assert cv.pose_stamped_to_goal(msg) == (150.0, -20.5)


def test_power_round_trip():
    msg = cdr_round_trip(cv.power_to_msg(1234.5, 9.87e6))
    assert msg.layout.dim[0].label == topics.POWER_LAYOUT_LABEL
    assert cv.msg_to_power(msg) == (1234.5, 9.87e6)


def test_diagnostics():
    arr = cdr_round_trip(cv.make_diagnostic_array(
        name='planner', level='warn', message='slow',
        values={'algorithm': 'ACOLS O/C', 'iterations': 100, 'runtime_s': 0.1 + 0.2},
        stamp=cv.sec_to_stamp(1)))
    (status,) = arr.status
    assert status.level == bytes([cv.DiagnosticLevel.WARN])
    values = {kv.key: kv.value for kv in status.values}
    assert values == {'algorithm': 'ACOLS O/C', 'iterations': '100',
                      'runtime_s': repr(0.1 + 0.2)}
    assert float(values['runtime_s']) == 0.1 + 0.2
    with pytest.raises(ValueError, match='unknown diagnostic level'):
        cv.make_diagnostic_status(name='x', level='bad', message='')


# --- markers ---------------------------------------------------------------------------
def test_static_markers():
    arr = cv.static_obstacle_markers([[1.0, 2.0, 3.0], [4.0, 5.0, 0.5]], stamp=cv.sec_to_stamp(0))
    arr = cdr_round_trip(arr)
    assert [m.id for m in arr.markers] == [0, 1]
    m = arr.markers[0]
    assert (m.pose.position.x, m.pose.position.y, m.scale.x, m.scale.y) == (1.0, 2.0, 6.0, 6.0)


def test_track_markers():
    tracks = np.zeros((2, 4, 2))
    tracks[1, :, 0] = np.arange(4)
    arr = cv.track_markers(tracks, stamp=cv.sec_to_stamp(0))
    assert len(arr.markers) == 2
    assert [p.x for p in arr.markers[1].points] == [0.0, 1.0, 2.0, 3.0]
    with pytest.raises(ConversionError):
        cv.track_markers([np.zeros(3)], stamp=cv.sec_to_stamp(0))


@pytest.mark.parametrize('speed', [0.0, 2.0, 4.0, 7.5, 10.0, 16.0])
def test_ship_domain_markers_match_zone_at(speed):
    """The drawn red/blue/green outlines are the boundaries the planner's cost scores: a point
    just inside an outline (towards the ellipse's centre) is in that zone or a worse one, a
    point just outside it is in a better one (usv_interfaces_py.domain.zone_at)."""
    from usv_interfaces_py.domain import domain_axes, ellipse_of, pack_vessels, zone_at
    from usv_interfaces_py.scenario import ShipDomain, Vessel

    dom = ShipDomain(side_ratio=0.5) if speed > 5 else ShipDomain()
    heading, x0, y0 = 0.7, 100.0, 50.0
    v = Vessel(1, x0, y0, heading, speed, 60.0, 12.0)
    axes = domain_axes(speed, 60.0, 12.0, dom)
    arr = cv.ship_domain_markers([[x0, y0]], [heading], [axes], stamp=cv.sec_to_stamp(0),
                                 zone_scales=(1.0, dom.blue_scale, dom.green_scale),
                                 n_points=64)
    assert [m.ns for m in arr.markers] == ['ship_domain/red', 'ship_domain/blue',
                                           'ship_domain/green']
    packed = pack_vessels([v], dom)
    tags = np.array([3.0, 2.0, 1.0])  # one vessel: the sum is the zone's tag
    _, c, _ = ellipse_of(*axes)
    cx, cy = x0 + c * math.cos(heading), y0 + c * math.sin(heading)

    def tag(x, y):
        return zone_at(x, y, 0.0, packed, tags, dom.blue_scale ** 2, dom.green_scale ** 2)[1]

    for marker, want in zip(arr.markers, (3.0, 2.0, 1.0), strict=True):
        xy = np.array([[p.x, p.y] for p in marker.points])
        np.testing.assert_allclose(xy[0], xy[-1])  # closed
        for px, py in xy[:-1]:
            ux, uy = cx - px, cy - py
            n = math.hypot(ux, uy)
            ux, uy = ux / n, uy / n
            assert tag(px + 0.5 * ux, py + 0.5 * uy) >= want
            assert tag(px - 0.5 * ux, py - 0.5 * uy) < want
    with pytest.raises(ConversionError, match='disagree'):
        cv.ship_domain_markers([[0, 0]], [0, 1], [[1, 1, 1]], stamp=cv.sec_to_stamp(0))


# --- topics ----------------------------------------------------------------------------
def test_topic_table_and_qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    assert topics.TOPIC_TYPES[topics.PLAN] == 'nav_msgs/msg/Path'
    assert set(topics.TOPIC_TYPES) >= {topics.CLOCK, topics.ODOM, topics.TRACKS, topics.STATIC,
                                       topics.GOAL, topics.PLAN, topics.MARKERS,
                                       topics.DIAGNOSTICS, topics.POWER}
    for topic in (topics.PLAN, topics.STATIC):
        q = topics.qos_for(topic)
        assert q.durability == DurabilityPolicy.TRANSIENT_LOCAL and q.depth == 1
        assert q.reliability == ReliabilityPolicy.RELIABLE
    assert topics.qos_for(topics.CLOCK).reliability == ReliabilityPolicy.BEST_EFFORT
    assert topics.qos_for(topics.ODOM).depth == 10
    assert topics.LATCHED_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL
    # issue #21: the live view's non-latched topics are *published* transient-local with a
    # keep-last 10 history, reliability unchanged; their subscriptions stay volatile
    from usv_tools.live import BRIDGED_TOPICS
    assert topics.HISTORY_TOPICS == set(BRIDGED_TOPICS) - topics.LATCHED_TOPICS
    for topic in topics.HISTORY_TOPICS:
        pub, sub = topics.publisher_qos(topic), topics.qos_for(topic)
        assert pub.durability == DurabilityPolicy.TRANSIENT_LOCAL and pub.depth == 10
        assert pub.history == HistoryPolicy.KEEP_LAST
        assert pub.reliability == sub.reliability == ReliabilityPolicy.RELIABLE
        assert sub.durability == DurabilityPolicy.VOLATILE and topics.offers_history(topic)
    for topic in (topics.CLOCK, topics.GOAL, topics.PLAN, topics.STATIC):
        assert topics.publisher_qos(topic) == topics.qos_for(topic)
    assert topics.offers_history(topics.PLAN) and not topics.offers_history(topics.CLOCK)
    assert not topics.offers_history(topics.GOAL)
    assert topics.HISTORY_QOS == topics.publisher_qos(topics.ODOM)
    from usv_interfaces_py.bag import message_class
    for msg_type in topics.TOPIC_TYPES.values():
        message_class(msg_type)  # every type is importable


def test_importing_interfaces_does_not_import_rclpy():
    """Message packages are fine at import; rclpy is loaded only where a function needs it."""
    import subprocess
    import sys

    code = ('import sys; import usv_interfaces_py.convert, usv_interfaces_py.topics, '
            'usv_interfaces_py.recording, usv_interfaces_py.bag, usv_interfaces_py.spin; '
            "assert 'rclpy' not in sys.modules, 'rclpy imported'")
    subprocess.run([sys.executable, '-c', code], check=True)

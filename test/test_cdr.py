"""The simulator's per-tick CDR encoders (usv_interfaces_py.cdr) against the messages
usv_interfaces_py.convert builds: the bytes decode, with rclpy's deserializer and with an
independent one (rosbags), to the same message, and are as long as rclpy's serialisation.
(rclpy leaves padding bytes unset, so the bytes themselves are not compared.)"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64MultiArray

from usv_interfaces_py import cdr
from usv_interfaces_py import convert as cv

JAZZY = get_typestore(Stores.ROS2_JAZZY)
RNG = np.random.default_rng(7)
STAMPS_NS = [0, 1, 999_999_999, 1_000_000_000, 3_392_300_000_000, int(RNG.integers(0, 10**13))]


@pytest.mark.parametrize('t_ns', STAMPS_NS)
@pytest.mark.parametrize('frames', [('map', 'base_link'), ('m', 'b'), ('odom_frame', 'a' * 9)])
def test_odometry_decodes_to_the_message_convert_builds(t_ns, frames):
    state = RNG.normal(size=6) * 300.0
    data = cdr.odom_cdr(state, t_ns, frame_id=frames[0], child_frame_id=frames[1])
    msg = cv.array_to_odom(state, cv.ns_to_stamp(t_ns), frame_id=frames[0],
                           child_frame_id=frames[1])
    assert deserialize_message(data, Odometry) == msg
    assert len(data) == len(serialize_message(msg))
    other = JAZZY.deserialize_cdr(data, 'nav_msgs/msg/Odometry')
    assert other.header.frame_id == frames[0] and other.child_frame_id == frames[1]
    assert (other.header.stamp.sec, other.header.stamp.nanosec) == divmod(t_ns, 10**9)
    assert other.pose.pose.position.x == state[0] and other.twist.twist.angular.z == state[5]


@pytest.mark.parametrize('n', [0, 1, 4, 17])
@pytest.mark.parametrize('frame', ['map', 'world_frame_x'])
def test_tracks_decode_to_the_cloud_convert_builds(n, frame):
    tracks = RNG.normal(size=(n, 7)) * 1000.0
    if n > 2:
        tracks[1, 2] = np.nan  # is_dense False
    t_ns = int(RNG.integers(0, 10**13))
    data = cdr.tracks_cdr(tracks, t_ns, frame_id=frame)
    msg = cv.tracks_to_cloud(tracks, cv.ns_to_stamp(t_ns), frame_id=frame)
    assert deserialize_message(data, PointCloud2) == msg
    assert len(data) == len(serialize_message(msg))
    other = JAZZY.deserialize_cdr(data, 'sensor_msgs/msg/PointCloud2')
    assert other.width == n and other.is_dense == (n <= 2)
    assert [f.name for f in other.fields] == list(cv.TRACK_FIELDS)
    assert bytes(other.data) == tracks.astype('<f4').tobytes()


def test_a_track_array_of_the_wrong_shape_is_refused():
    with pytest.raises(ValueError, match=r'\(n, 7\)'):
        cdr.tracks_cdr(np.zeros((2, 6)), 0, frame_id='map')
    with pytest.raises(ValueError, match='6 elements'):
        cdr.odom_cdr(np.zeros(5), 0, frame_id='map', child_frame_id='base_link')


@pytest.mark.parametrize('t_ns', STAMPS_NS)
def test_clock_is_rclpys_bytes(t_ns):
    msg = Clock(clock=cv.ns_to_stamp(t_ns))
    assert cdr.clock_cdr(t_ns) == serialize_message(msg)  # no padding: the same bytes
    assert deserialize_message(cdr.clock_cdr(t_ns), Clock) == msg


@pytest.mark.parametrize('power, energy', [(0.0, 0.0), (123.5, 4.2e9), (-1.0, float('nan'))])
def test_power_decodes_to_the_message_convert_builds(power, energy):
    data = cdr.power_cdr(power, energy)
    msg = cv.power_to_msg(power, energy)
    back = deserialize_message(data, Float64MultiArray)
    assert back.layout == msg.layout and len(data) == len(serialize_message(msg))
    np.testing.assert_array_equal(np.asarray(back.data), [power, energy])
    other = JAZZY.deserialize_cdr(data, 'std_msgs/msg/Float64MultiArray')
    assert other.layout.dim[0].label == msg.layout.dim[0].label
    assert cv.msg_to_power(back)[0] == power


# --- the planner's fast path: the same values as deserialize_message and convert -------
def _cloud_msg(rows, fields, *, datatype=7, height=1, bigendian=False, frame='map'):
    from sensor_msgs.msg import PointField
    msg = cv.array_to_cloud(rows, fields, cv.ns_to_stamp(12_345_678_901), frame_id=frame)
    msg.fields = [PointField(name=f.name, offset=f.offset, datatype=datatype, count=1)
                  for f in msg.fields]
    msg.height, msg.is_bigendian = height, bigendian
    if height != 1:
        msg.width = len(rows) // height
        msg.row_step = msg.point_step * msg.width
    return msg


@pytest.mark.parametrize('frames', [('map', 'base_link'), ('m', ''), ('odom', 'b' * 5)])
def test_odometry_bytes_read_back_as_rclpy_and_convert_read_them(frames):
    for k in range(20):
        state = RNG.normal(size=6) * 100.0
        msg = cv.array_to_odom(state, cv.ns_to_stamp(int(RNG.integers(0, 10**13))),
                               frame_id=frames[0], child_frame_id=frames[1])
        msg.pose.pose.orientation.x = float(RNG.normal()) * (k % 2)  # not only yaw
        for data in (serialize_message(msg), cdr.odom_cdr(state, 0, frame_id=frames[0],
                                                          child_frame_id=frames[1])):
            ref = deserialize_message(data, Odometry)
            stamp, frame, got = cdr.decode_odom(data)
            assert (stamp, frame) == (cv.stamp_to_sec(ref.header.stamp), ref.header.frame_id)
            np.testing.assert_array_equal(got, cv.odom_to_array(ref))


def test_tracks_bytes_read_back_as_rclpy_and_convert_read_them():
    for n in (0, 1, 5, 40):
        rows = RNG.normal(size=(n, 7)) * 500.0
        if n:
            rows[0, 3] = np.nan
        data = serialize_message(_cloud_msg(rows, cv.TRACK_FIELDS, frame='world'))
        # as DDS delivers it: the payload padded to a multiple of 4 bytes
        for wire in (data, data + b'\x00' * (-len(data) % 4)):
            stamp, frame, got = cdr.decode_cloud(wire, cv.TRACK_FIELDS)
            ref = deserialize_message(wire, PointCloud2)
            assert (stamp, frame) == (cv.stamp_to_sec(ref.header.stamp), 'world')
            np.testing.assert_array_equal(got, cv.cloud_to_tracks(ref))


@pytest.mark.parametrize('variant', ['float64', 'two rows', 'big-endian', 'other order',
                                     'extra field', 'truncated', 'trailing bytes',
                                     'big-endian encapsulation'])
def test_any_other_cloud_layout_is_left_to_the_general_path(variant):
    rows = RNG.normal(size=(4, 7))
    fields = cv.TRACK_FIELDS
    kw = {'float64': {'datatype': 8}, 'two rows': {'height': 2},
          'big-endian': {'bigendian': True}}.get(variant, {})
    if variant == 'other order':
        fields = fields[::-1]
    if variant == 'extra field':
        fields, rows = fields + ('z',), np.hstack([rows, rows[:, :1]])
    data = serialize_message(_cloud_msg(rows, fields, **kw))
    if variant == 'truncated':
        data = data[:-9]
    if variant == 'trailing bytes':
        data = data + b'\x00' * (4 + (-len(data)) % 4)  # beyond the wire's padding to 4
    if variant == 'big-endian encapsulation':
        data = b'\x00\x00' + data[2:]
    assert cdr.decode_cloud(data, cv.TRACK_FIELDS) is None


@pytest.mark.parametrize('cut', [1, 8, 30, 100])
def test_odometry_that_does_not_add_up_is_left_to_the_general_path(cut):
    data = cdr.odom_cdr(np.ones(6), 0, frame_id='map', child_frame_id='base_link')
    assert cdr.decode_odom(data[:-cut]) is None
    assert cdr.decode_odom(b'\x00\x00' + data[2:]) is None  # big-endian CDR
    bad = bytearray(data)
    bad[16] = 0xFF  # the frame id is not UTF-8
    assert cdr.decode_odom(bytes(bad)) is None


@pytest.mark.parametrize('bag', ['headon', 'crossing', 'overtaking'])
def test_recorded_wire_bytes_take_the_fast_path_with_the_same_values(bag):
    """The planner bags in test/data hold the bytes as DDS delivered them (padded): each
    odometry and tracks message reads on the fast path, to what rclpy and convert read."""
    from pathlib import Path

    from mcap.reader import make_reader

    path = next((Path(__file__).parent / 'data' / bag).glob('*.mcap'))
    seen = {'/usv/odom': 0, '/obstacles/tracks': 0}
    with path.open('rb') as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=list(seen)):
            data = message.data
            if channel.topic == '/usv/odom':
                stamp, frame, got = cdr.decode_odom(data)
                ref = deserialize_message(data, Odometry)
                np.testing.assert_array_equal(got, cv.odom_to_array(ref))
            else:
                stamp, frame, got = cdr.decode_cloud(data, cv.TRACK_FIELDS)
                ref = deserialize_message(data, PointCloud2)
                np.testing.assert_array_equal(got, cv.cloud_to_tracks(ref))
            assert (stamp, frame) == (cv.stamp_to_sec(ref.header.stamp), ref.header.frame_id)
            seen[channel.topic] += 1
    assert min(seen.values()) > 10

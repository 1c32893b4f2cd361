"""law_nav.bag: split rosbag2 bags that rosbags' Reader and the mcap library both read back."""
import re
import sqlite3

import pytest
import rclpy
from builtin_interfaces.msg import Time
from conftest import REPO
from geometry_msgs.msg import Pose2D
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.context import Context
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from std_msgs.msg import String

from law_nav import bag
from law_nav.ros.recorder_node import message_class
from law_nav_sim import rviz
from law_nav_sim.episode import load
from law_nav_sim.interface import POSE2D, STRING
from law_nav_sim.world import Pose


def sample_message(msgtype, topic, i):
    """Message ``i`` of ``topic``: a String or Pose2D of its own, or an RViz message as the nodes make it."""
    stamp = Time(sec=i)
    if msgtype == STRING:
        return String(data=f'{topic} {i} ✓')
    if msgtype == POSE2D:
        return Pose2D(x=float(i), y=2.0, theta=1.5)
    if topic == '/map_markers':
        return rviz.map_markers(load('demo'), stamp)
    if topic == '/robot_pose':
        return rviz.pose_stamped(Pose(i, 2, 90), stamp)
    if topic == '/diagnostics':
        return rviz.diagnostics(stamp, 'sim', 'ok', f'{i} ✓', {'episode': i})
    return rviz.path([Pose(0, 0, 90), Pose(i, 0, 90)], stamp)   # /path, /plan


def summary(msg):
    """What tells the sample messages apart, in rclpy's classes and in rosbags' alike."""
    if hasattr(msg, 'data'):
        return msg.data
    if hasattr(msg, 'theta'):
        return msg.x
    return (msg.markers[0].header if hasattr(msg, 'markers') else msg.header).stamp.sec


def sample():
    """(topic, timestamp, rclpy message) for every recorded topic, twice."""
    out = []
    for i in range(2):
        for topic, (msgtype, _, _) in bag.TOPICS.items():
            out.append((topic, 1_000 + 10 * len(out), sample_message(msgtype, topic, i)))
    return out


def write(path, storage, messages, split_every):
    writer = bag.BagWriter(path, storage)
    for n, (topic, t, msg) in enumerate(messages, 1):
        writer.write(topic, t, serialize_message(msg))
        if n % split_every == 0:
            writer.split()
    writer.close()


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_split_bag_reads_back_byte_for_byte_and_appends(tmp_path, storage):
    path, messages = tmp_path / 'run', sample()
    half = len(messages) // 2
    write(path, storage, messages[:half], split_every=3)
    write(path, storage, messages[half:], split_every=100)   # a second run appends one file
    per_file = [3] * (half // 3) + [half % 3] * (half % 3 > 0) + [len(messages) - half]
    suffix = bag.STORAGES[storage][1]
    files = [f'run_{i}{suffix}' for i in range(len(per_file))]
    assert sorted(p.name for p in path.iterdir()) == sorted(files + ['metadata.yaml'])

    info = bag.read_metadata(path)
    assert info['version'] == 9 and info['storage_identifier'] == storage
    assert info['relative_file_paths'] == files == [f['path'] for f in info['files']]
    assert [f['message_count'] for f in info['files']] == per_file
    assert info['message_count'] == len(messages)
    assert info['starting_time']['nanoseconds_since_epoch'] == messages[0][1]
    assert info['duration']['nanoseconds'] == messages[-1][1] - messages[0][1]
    counts = {t['topic_metadata']['name']: t['message_count'] for t in info['topics_with_message_count']}
    assert counts == {topic: 2 for topic in bag.TOPICS}
    for t in info['topics_with_message_count']:
        meta = t['topic_metadata']
        assert meta['type'] == bag.TOPICS[meta['name']][0] and meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'].startswith('RIHS01_')
        [qos] = meta['offered_qos_profiles']   # as the publishers offer it (law_nav_sim.interface)
        _, latched, depth = bag.TOPICS[meta['name']]
        assert (qos['durability'], qos['depth']) == ('transient_local' if latched else 'volatile', depth)

    with Reader(path) as reader:
        raw = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    assert [(topic, t) for topic, t, _ in raw] == [(topic, t) for topic, t, _ in messages]
    for (topic, _, data), (_, _, msg) in zip(raw, messages):
        written = serialize_message(msg)   # (float32 fields such as colours are rounded)
        assert deserialize_message(data, type(msg)) == deserialize_message(written, type(msg)), topic
        if isinstance(msg, (String, Pose2D)):   # rclpy leaves the alignment padding inside the RViz
            assert data == written, topic       # messages uninitialised: their bytes differ there
    decoded = [(topic, t, summary(m)) for topic, t, m in bag.messages(path)]
    assert decoded == [(topic, t, summary(msg)) for topic, t, msg in messages]
    assert [m for m in bag.messages(path, ('/nothing',))] == []

    if storage == 'mcap':   # every file opens on its own with the mcap library's ROS 2 decoder
        seen = []
        for f in files:
            with open(path / f, 'rb') as stream:
                reader = make_reader(stream, decoder_factories=[DecoderFactory()])
                seen += [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages()]
        assert [(topic, t, summary(m)) for topic, t, m in seen] == \
            [(topic, t, summary(msg)) for topic, t, msg in messages]


def test_a_hard_killed_writer_loses_only_its_open_file(tmp_path):
    path = tmp_path / 'run'
    write(path, 'mcap', sample()[:4], split_every=4)
    dead = bag.BagWriter(path)
    dead.write('/action', 5_000, serialize_message(String(data='forward')))
    dead.writer.abort()   # as if the process were killed: no close, no metadata
    again = bag.BagWriter(path)
    assert again.abandoned() == [str(path / '.partial' / 'run_1' / 'run_1.mcap')]
    again.write('/action', 6_000, serialize_message(String(data='left')))
    again.close()
    assert bag.read_metadata(path)['relative_file_paths'] == ['run_0.mcap', 'run_2.mcap']
    assert [m.data for topic, _, m in bag.messages(path, ('/action',))] == ['left']


def test_refusals(tmp_path):
    write(tmp_path / 'run', 'mcap', sample()[:2], split_every=5)
    with pytest.raises(bag.BagError, match='holds mcap'):
        bag.BagWriter(tmp_path / 'run', 'sqlite3')
    with pytest.raises(bag.BagError, match='unknown storage'):
        bag.BagWriter(tmp_path / 'other', 'rosbag1')
    (tmp_path / 'stuff').mkdir()
    (tmp_path / 'stuff' / 'notes.txt').write_text('hello')
    with pytest.raises(bag.BagError, match='not a bag'):
        bag.BagWriter(tmp_path / 'stuff')
    with pytest.raises(bag.BagError, match='no metadata.yaml'):
        list(bag.messages(tmp_path / 'stuff'))


def test_a_file_moved_in_but_not_yet_listed_is_never_overwritten(tmp_path):
    path = tmp_path / 'run'
    write(path, 'mcap', sample()[:2], split_every=5)
    (path / 'run_1.mcap').write_bytes(b'half')   # killed between the move and metadata.yaml
    write(path, 'mcap', sample()[:2], split_every=5)
    assert bag.read_metadata(path)['relative_file_paths'] == ['run_0.mcap', 'run_2.mcap']
    assert (path / 'run_1.mcap').read_bytes() == b'half'
    assert len(list(bag.messages(path))) == 4


def live_type_hashes():
    """{type: RIHS01 hash} as rclpy reports them for publishers of the recorded types."""
    context = Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('law_nav_type_hash', context=context)
        hashes = {}
        for msgtype in {msgtype for msgtype, _, _ in bag.TOPICS.values()}:
            topic = f'/law_nav_hash_{msgtype.split("/")[-1].lower()}'
            node.create_publisher(message_class(msgtype), topic, 1)
            [info] = node.get_publishers_info_by_topic(topic)
            hashes[msgtype] = str(info.topic_type_hash)
        node.destroy_node()
        return hashes
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bags_carry_the_distro_and_type_hashes_rosbag2_on_jazzy_writes(tmp_path, storage):
    path = tmp_path / 'run'
    write(path, storage, sample(), split_every=100)
    info = bag.read_metadata(path)
    assert info['ros_distro'] == 'jazzy'
    live = live_type_hashes()
    hashes = {t['topic_metadata']['name']: t['topic_metadata']['type_description_hash']
              for t in info['topics_with_message_count']}
    assert hashes == {topic: live[msgtype] for topic, (msgtype, _, _) in bag.TOPICS.items()}
    with Reader(path) as reader:
        assert reader.ros_distro == 'jazzy'
    if storage == 'sqlite3':
        with sqlite3.connect(path / 'run_0.db3') as db:
            assert db.execute('SELECT ros_distro FROM schema').fetchall() == [('jazzy',)]
        return
    with open(path / 'run_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert reader.get_header().profile == 'ros2'
        records = [(m.name, m.metadata) for m in reader.iter_metadata()]   # through the index
    assert [name for name, _ in records] == ['rosbag2'] and \
        [i.name for i in summary.metadata_indexes] == ['rosbag2']
    # what ros2 bag reads when metadata.yaml is missing, and what rosbags wrote beside it
    assert records[0][1]['ROS_DISTRO'] == 'jazzy' and set(records[0][1]) == {'ROS_DISTRO',
                                                                             'serialized_metadata'}
    assert 'ros_distro: jazzy' in records[0][1]['serialized_metadata']
    channels = {c.topic: c.metadata for c in summary.channels.values()}
    assert set(channels) == set(bag.TOPICS)
    for topic, metadata in channels.items():
        assert set(metadata) == {'offered_qos_profiles', 'topic_type_hash'}
        assert metadata['topic_type_hash'] == hashes[topic]
        assert 'reliability: reliable' in metadata['offered_qos_profiles']


def test_bag_md_lists_every_recorded_topic_with_its_type_and_offered_qos():
    row = r'^  \| `(/\w+)` \| `([\w/]+)`[^|]* \| reliable, (transient local|volatile), depth (\d+) \|'
    table = re.findall(row, (REPO / 'msg_docs' / 'bag.md').read_text(), re.M)
    assert [(topic, msgtype, durability == 'transient local', int(depth))
            for topic, msgtype, durability, depth in table] == \
        [(topic, *recorded) for topic, recorded in bag.TOPICS.items()]

"""rosbag2 bags of law_nav runs, written and read with ``rosbags`` and ``mcap`` (``msg_docs/bag.md``).

A bag is a directory with ``metadata.yaml`` (rosbag2 version 9) and one or more storage files
``<name>_<i>.mcap`` (or ``.db3``), exactly like a split ``ros2 bag record`` bag. ``BagWriter`` writes
one storage file at a time; ``split`` finishes it: the file is closed and then listed in
``metadata.yaml``, which is replaced atomically. A finished file is never touched again, so a fault
can lose at most the open one, and ``BagWriter`` on an existing bag appends new files to it.
Messages are stored as CDR bytes of the standard Jazzy types, as rclpy serializes them.
As rosbag2 on Jazzy does, the bag says ``ros_distro: jazzy`` (metadata.yaml, the metadata inside
each storage file) and every MCAP channel carries its ``topic_type_hash`` (RIHS01) next to its
``offered_qos_profiles``.
"""
import copy
import importlib.util
import shutil
from importlib.metadata import version
from io import StringIO
from pathlib import Path

from mcap.writer import CompressionType as McapCompression
from mcap.writer import Writer as McapFileWriter
from rosbags.interfaces import (
    MessageDefinitionFormat,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer
from rosbags.typesys import Stores, get_typestore
from ruamel.yaml import YAML, YAMLError

from law_nav_sim.interface import (
    ACTION,
    EPISODE,
    EPISODE_END,
    INSTRUCTION,
    OBSERVATION,
    OUTCOME,
    POSE,
    RVIZ_TOPICS,
    TF,
)

# topic -> (type, latched, depth): law_nav's topics, then the RViz ones (a bag replays into RViz), with
# the QoS their publishers offer (law_nav_sim.interface), recorded in metadata.yaml so that a player
# offers the same. Latched topics are reliable + transient local; the others reliable + volatile.
# /tf where tf2_msgs is installed (a ROS 2 install; the sim publishes it only there: msg_docs/tf.md).
WITH_TF = importlib.util.find_spec('tf2_msgs') is not None
TOPICS = {f'/{t.name}': (t.type, t.qos.latched, t.qos.depth)
          for t in (EPISODE, INSTRUCTION, OBSERVATION, POSE, ACTION, EPISODE_END, OUTCOME, *RVIZ_TOPICS,
                    *(TF,) * WITH_TF)}
STORAGES = {'mcap': (StoragePlugin.MCAP, '.mcap'), 'sqlite3': (StoragePlugin.SQLITE3, '.db3')}
PARTIAL = '.partial'   # storage files being written, inside the bag directory
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
ROS_DISTRO = 'jazzy'


class BagError(RuntimeError):
    """A bag that cannot be opened, read or appended to."""


def offered_qos(latched, depth):
    """The QoS recorded for a topic (``offered_qos_profiles`` in metadata.yaml)."""
    infinite = QosTime(9223372036, 854775807)   # RMW_DURATION_INFINITE, as ros2 bag writes it
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               infinite, infinite, QosLiveliness.AUTOMATIC, infinite, False)


def as_jazzy(serialized_metadata):
    """The serialized metadata of rosbags, with the ``ros_distro`` rosbag2 on Jazzy writes."""
    return serialized_metadata.replace('ros_distro: rosbags', f'ros_distro: {ROS_DISTRO}')


class JazzyMcap:
    """The MCAP storage of rosbag2 on Jazzy, written with the ``mcap`` library for rosbags' Writer.

    As ``rosbag2_storage_mcap`` writes them: profile ``ros2``, uncompressed chunks, one schema per
    type (its ``ros2msg`` definition), one channel per topic whose metadata holds
    ``offered_qos_profiles`` and ``topic_type_hash``, and a metadata record ``rosbag2`` with
    ``ROS_DISTRO`` (what ``ros2 bag`` reads when metadata.yaml is missing) next to the
    ``serialized_metadata`` that rosbags adds.
    """

    def __init__(self, path, compression):
        """Create ``path/<name>.mcap`` (never overwriting); rosbags' file compression is not used."""
        self.path = path / f'{path.name}.mcap'
        self.stream = self.path.open('xb')
        self.mcap = McapFileWriter(self.stream, compression=McapCompression.NONE)
        self.mcap.start(profile='ros2', library=f'law_nav (mcap {version("mcap")})')
        self.schemas, self.channels = {}, {}

    def add_msgtype(self, connection):
        """Add the schema of ``connection``'s type."""
        encoding = 'ros2msg' if connection.msgdef.format == MessageDefinitionFormat.MSG else 'ros2idl'
        self.schemas[connection.msgtype] = self.mcap.register_schema(
            connection.msgtype, encoding, connection.msgdef.data.encode())

    def add_connection(self, connection, offered_qos_profiles):
        """Add a channel whose metadata holds ``offered_qos_profiles`` and ``topic_type_hash``."""
        self.channels[connection.id] = self.mcap.register_channel(
            connection.topic, connection.ext.serialization_format, self.schemas[connection.msgtype],
            {'offered_qos_profiles': offered_qos_profiles, 'topic_type_hash': connection.digest})

    def write(self, connection, timestamp, data):
        """Add one message (log and publish time ``timestamp``, as rosbag2 stores them)."""
        self.mcap.add_message(self.channels[connection.id], timestamp, bytes(data), timestamp)

    def close(self, version, metadata):
        """Write the ``rosbag2`` metadata record and the summary; close the file."""
        self.mcap.add_metadata('rosbag2', {'serialized_metadata': as_jazzy(metadata),
                                           'ROS_DISTRO': ROS_DISTRO})
        self.mcap.finish()
        self.stream.close()

    def abort(self):
        """Close without a summary."""
        self.stream.close()


class JazzySqlite3(Sqlite3Writer):
    """rosbags' SQLite storage, with the ros_distro of rosbag2 on Jazzy."""

    SQLITE_SCHEMA = Sqlite3Writer.SQLITE_SCHEMA.replace("'rosbags'", f"'{ROS_DISTRO}'")

    def close(self, version, metadata):
        """Finish the database; its metadata says ``ros_distro: jazzy``."""
        super().close(version, as_jazzy(metadata))


class JazzyWriter(Writer):
    """rosbags' bag writer with the Jazzy storage plugins above."""

    STORAGE_PLUGINS = {StoragePlugin.SQLITE3: JazzySqlite3, StoragePlugin.MCAP: JazzyMcap}


def _yaml():
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    yaml.width = 4096   # keep long values (type hashes) on one line
    return yaml


def read_metadata(path):
    """Return the ``rosbag2_bagfile_information`` of the bag at ``path``; raise BagError if none."""
    meta = Path(path) / 'metadata.yaml'
    try:
        info = _yaml().load(meta.read_text())['rosbag2_bagfile_information']
        if not isinstance(info, dict):
            raise TypeError('rosbag2_bagfile_information is not a mapping')
    except FileNotFoundError:
        raise BagError(f'{path} is not a bag: no metadata.yaml (no storage file was finished)') from None
    except (KeyError, TypeError, YAMLError, UnicodeDecodeError, OSError) as e:
        raise BagError(f'{meta}: not rosbag2 metadata ({type(e).__name__}: {e})') from None
    return info


def _write_metadata(path, info):
    text = StringIO()
    _yaml().dump({'rosbag2_bagfile_information': info}, text)
    tmp = Path(path) / 'metadata.yaml.tmp'
    tmp.write_text(text.getvalue())
    tmp.replace(Path(path) / 'metadata.yaml')


def merge_metadata(info, part):
    """Return bag metadata ``info`` (or None) with the finished storage file ``part`` appended."""
    if info is None:
        return copy.deepcopy(part)
    info = copy.deepcopy(info)
    end = max(f['starting_time']['nanoseconds_since_epoch'] + f['duration']['nanoseconds']
              for f in info['files'] + part['files'])
    start = min(info['starting_time']['nanoseconds_since_epoch'],
                part['starting_time']['nanoseconds_since_epoch'])
    info['starting_time'] = {'nanoseconds_since_epoch': start}
    info['duration'] = {'nanoseconds': end - start}
    info['message_count'] += part['message_count']
    info['relative_file_paths'] += part['relative_file_paths']
    info['files'] += part['files']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    for t in part['topics_with_message_count']:
        if t['topic_metadata']['name'] in topics:
            topics[t['topic_metadata']['name']]['message_count'] += t['message_count']
        else:
            info['topics_with_message_count'].append(t)
    return info


class BagWriter:
    """Write messages of ``TOPICS`` into the bag at ``path``, creating it or appending to it."""

    def __init__(self, path, storage='mcap', custom_data=None):
        """Open (lazily) a new storage file of kind ``storage`` (mcap | sqlite3) in bag ``path``.

        ``custom_data`` ({str: str}) goes into the ``custom_data`` of the bag's metadata.yaml.
        """
        if storage not in STORAGES:
            raise BagError(f'unknown storage {storage!r}; use one of {", ".join(STORAGES)}')
        self.path, self.storage = Path(path), storage
        self.info = read_metadata(path) if (self.path / 'metadata.yaml').exists() else None
        if self.info and self.info['storage_identifier'] != storage:
            raise BagError(f'{path} holds {self.info["storage_identifier"]} storage files, '
                           f'not {storage}')
        if self.path.exists() and not self.info and any(p.name != PARTIAL for p in self.path.iterdir()):
            raise BagError(f'{path} exists and is not a bag')   # (only a killed writer's .partial/ is fine)
        self.writer, self.connections, self.custom_data = None, {}, custom_data or {}

    def _next_name(self):
        """``<bag name>_<i>`` for the first i above every storage file, finished or abandoned."""
        taken = [p.stem for p in self.path.glob('*' + STORAGES[self.storage][1])]
        if (self.path / PARTIAL).is_dir():
            taken += [p.name for p in (self.path / PARTIAL).iterdir()]
        used = [int(s.rsplit('_', 1)[1]) for s in taken if s.rsplit('_', 1)[-1].isdigit()]
        return f'{self.path.name}_{max(used, default=-1) + 1}'

    def abandoned(self):
        """Storage files a hard-killed writer left unfinished (not in the bag, never read)."""
        partial = self.path / PARTIAL
        return sorted(str(p) for p in partial.glob('*/*')) if partial.is_dir() else []

    def _open(self):
        plugin, _ = STORAGES[self.storage]
        self.writer = JazzyWriter(self.path / PARTIAL / self._next_name(), version=9,
                                  storage_plugin=plugin)
        self.writer.open()
        for key, value in self.custom_data.items():
            self.writer.set_custom_data(key, value)
        self.connections = {
            topic: self.writer.add_connection(topic, msgtype, typestore=TYPESTORE,
                                              offered_qos_profiles=[offered_qos(latched, depth)])
            for topic, (msgtype, latched, depth) in TOPICS.items()}

    def write(self, topic, timestamp_ns, data):
        """Append one message (CDR bytes) of a topic in ``TOPICS`` at ``timestamp_ns``."""
        if self.writer is None:
            self._open()
        self.writer.write(self.connections[topic], timestamp_ns, bytes(data))

    def split(self):
        """Finish the open storage file, if a message was written, and list it in metadata.yaml."""
        if self.writer is None:
            return
        writer, self.writer = self.writer, None
        writer.close()
        name = writer.path.name + STORAGES[self.storage][1]
        (writer.path / name).replace(self.path / name)
        self.info = merge_metadata(self.info, {**read_metadata(writer.path), 'ros_distro': ROS_DISTRO})
        _write_metadata(self.path, self.info)
        shutil.rmtree(writer.path)
        if not any((self.path / PARTIAL).iterdir()):
            (self.path / PARTIAL).rmdir()

    close = split


def messages(path, topics=None):
    """Yield (topic, timestamp_ns, message) from the bag at ``path``, file by file, in write order.

    A bag that cannot be read (bad metadata, a truncated or foreign storage file, a message that
    does not decode) raises BagError naming the problem.
    """
    read_metadata(path)
    try:
        with Reader(path) as reader:
            wanted = [c for c in reader.connections if topics is None or c.topic in topics]
            if not wanted:
                return
            for connection, timestamp, data in reader.messages(connections=wanted):
                yield connection.topic, timestamp, TYPESTORE.deserialize_cdr(data, connection.msgtype)
    except BagError:
        raise
    except Exception as e:   # rosbags, mcap and sqlite3 errors of every kind for damaged files
        raise BagError(f'{path}: cannot read the bag ({type(e).__name__}: {e})') from None

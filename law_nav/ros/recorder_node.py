"""The recorder node (``ros2 run law_nav recorder``): record a live law_nav graph into a rosbag2 bag.

It subscribes to every topic of ``law_nav.bag.TOPICS`` with ``raw=True`` (the CDR bytes go to the
bag untouched, stamped with the node clock at reception, as ``ros2 bag record`` does) and closes
the bag cleanly on Ctrl-C or SIGTERM. Parameters: ``bag`` (directory; an existing bag is appended
to), ``storage`` (mcap | sqlite3) and ``split_outcomes`` (finish a storage file after every N
``/outcome`` messages; 0: only at exit). See ``msg_docs/bag.md``.
"""
import importlib
import sys
import time
from collections import Counter

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from law_nav.bag import TOPICS, BagError, BagWriter
from law_nav_sim.interface import Qos, profile
from law_nav_sim.node_main import run_node

DEPTH = 1000   # messages a subscription queues while the writer is busy
BAG_NAME = 'law_nav_%Y_%m_%d-%H_%M_%S'   # the default bag directory (strftime of the start time)
PARAMETERS = {   # name: (default, description)
    'bag': (BAG_NAME, 'bag directory to write (the default is named after the start time); an '
                      'existing law_nav bag is appended to'),
    'storage': ('mcap', 'storage plugin of new files: mcap (as Jazzy records) or sqlite3'),
    'split_outcomes': (0, 'finish a storage file after every N /outcome messages (0: only at exit)'),
}


def message_class(msgtype):
    """The rclpy class of a type name such as ``std_msgs/msg/String``."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def subscription_qos(latched):
    """Reliable, deep enough that no burst is dropped; transient local for latched topics.

    Transient local makes a latched topic's current message recorded too.
    """
    return profile(Qos(DEPTH, latched))


class Recorder:
    """Raw subscriptions on ``node`` that write every message of ``TOPICS`` to ``writer``.

    ``listen(topic, fn)`` adds a callback run with the raw bytes after they are written, so
    whoever listens knows the message is in the bag; ``written`` counts them, topic by topic.
    """

    def __init__(self, node, writer):
        """Subscribe ``node`` to every recorded topic."""
        self.node, self.writer, self.listeners, self.written = node, writer, {}, Counter()
        self.subscriptions = {
            topic: node.create_subscription(message_class(msgtype), topic,
                                            lambda data, topic=topic: self._on_message(topic, data),
                                            subscription_qos(latched), raw=True)
            for topic, (msgtype, latched, _) in TOPICS.items()}

    def matched(self):
        """Whether every publisher on a recorded topic is matched, so that its messages are recorded."""
        return all(sub.get_publisher_count() >= self.node.count_publishers(topic)
                   for topic, sub in self.subscriptions.items())

    def listen(self, topic, fn):
        """Call ``fn(data)`` with each message of ``topic`` once it is written."""
        self.listeners.setdefault(topic, []).append(fn)

    def _on_message(self, topic, data):
        self.writer.write(topic, self.node.get_clock().now().nanoseconds, data)
        self.written[topic] += 1
        for fn in self.listeners.get(topic, []):
            fn(data)


class RecorderNode(Node):
    """Record ``TOPICS`` from whatever graph is running into the bag named by parameter ``bag``."""

    def __init__(self, **kwargs):
        """Declare the parameters and subscribe; raise BagError if the bag cannot be written."""
        super().__init__('recorder', **kwargs)
        bag, storage, self.split_every = (
            self.declare_parameter(name, default, ParameterDescriptor(description=about)).value
            for name, (default, about) in PARAMETERS.items())
        bag = time.strftime(bag) if bag == BAG_NAME else bag
        self.writer = BagWriter(bag, storage)
        self.outcomes = 0
        Recorder(self, self.writer).listen('/outcome', self._on_outcome)
        self.get_logger().info(f'recording {", ".join(TOPICS)} into {bag} ({storage})')

    def _on_outcome(self, _):
        self.outcomes += 1
        if self.split_every and self.outcomes % self.split_every == 0:
            self.writer.split()

    def destroy_node(self):
        """Finish the open storage file, then destroy the node."""
        self.writer.close()
        super().destroy_node()


def main(args=None):
    """Record until Ctrl-C or SIGTERM; return 1 if the bag cannot be written."""
    return run_node(RecorderNode, 'recorder', (BagError,), args, __doc__, PARAMETERS)


if __name__ == '__main__':
    sys.exit(main())

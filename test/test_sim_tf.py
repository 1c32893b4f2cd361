"""The sim's map -> base_link transform on /tf, read over DDS as RViz reads it (tf2_msgs: msg_docs/tf.md)."""
import json
import math
import sys
import time

from helpers import tf2
from helpers.graph import TIMEOUT
from helpers.processes import sim_process
from rosbags.typesys import Stores, get_typestore

from law_nav_sim import interface
from law_nav_sim.client import connect

# A /tf subscriber with the QoS of tf2_ros' TransformListener (reliable, volatile, depth 100), as
# RViz has: one JSON line per transform, and the type hash its publisher offers.
READER = """
import json, rclpy
from tf2_msgs.msg import TFMessage
from law_nav_sim import interface
rclpy.init()
node = rclpy.create_node('law_nav_tf_reader')
def on_tf(msg):
    hashes = sorted({str(i.topic_type_hash) for i in node.get_publishers_info_by_topic('/tf')})
    for t in msg.transforms:
        print(json.dumps({'parent': t.header.frame_id, 'child': t.child_frame_id,
                          'stamp': t.header.stamp.sec + 1e-9 * t.header.stamp.nanosec,
                          'xyz': [getattr(t.transform.translation, a) for a in 'xyz'],
                          'q': [t.transform.rotation.z, t.transform.rotation.w], 'hashes': hashes}),
              flush=True)
interface.subscription(node, TFMessage, interface.TF, on_tf)
rclpy.spin(node)
"""


def transforms(reader):
    return [json.loads(line) for line in reader.output().splitlines() if line.startswith('{')]


def wait_for(reader, what, done):
    deadline = time.monotonic() + TIMEOUT
    while not done(transforms(reader)):
        reader.check()
        assert time.monotonic() < deadline, f'no {what} on /tf within {TIMEOUT} s:\n{reader.output()}'
        time.sleep(0.1)
    return transforms(reader)


def test_the_sim_publishes_map_to_base_link_on_tf_as_rviz_reads_it():
    env = tf2.env()
    with sim_process(env=env) as sim, \
            sim_process(command=[sys.executable, '-c', READER], env=env) as reader:
        start = wait_for(reader, 'start pose', bool)[0]
        assert (start['parent'], start['child']) == ('map', 'base_link')
        assert start['xyz'] == [0.0, 0.0, 0.0] and start['q'] == [0.0, 1.0]   # heading 90: east, yaw 0
        with connect('law_nav_tf') as client:
            client.act('right')   # heading 180: south, yaw -pi/2
            assert client.act('forward')['pose'] == {'x': 0, 'y': 1, 'heading': 180}
        seen = wait_for(reader, 'the pose after right, forward', lambda ts: ts and ts[-1]['xyz'][1] == -1)
        last = seen[-1]
        assert last['xyz'] == [0.0, -1.0, 0.0]   # SAIL y grows downward, map y upward
        assert math.isclose(last['q'][0], -math.sqrt(0.5)) and math.isclose(last['q'][1], math.sqrt(0.5))
        # repeated with a fresh stamp while the robot stands still (RViz drops frames gone stale)
        again = wait_for(reader, 'a repeat',
                         lambda ts: len(ts) > len(seen) and ts[-1]['stamp'] > last['stamp'])
        assert again[-1]['xyz'] == last['xyz']
        # the type RViz subscribes to in a ROS 2 Jazzy install: the same type hash
        assert last['hashes'] == [get_typestore(Stores.ROS2_JAZZY).hash_rihs01('tf2_msgs/msg/TFMessage')]
        assert f'no /{interface.TF.name}' not in sim.output()


def test_without_tf2_msgs_one_line_says_why():
    with sim_process() as sim, connect('law_nav_no_tf') as client:
        client.act('forward')
        [line] = [line for line in sim.output().splitlines() if '/tf' in line]
        assert 'no /tf: tf2_msgs is not installed' in line and 'msg_docs/tf.md' in line

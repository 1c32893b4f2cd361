"""Bags written by hand for the readers of recorded runs (``law-nav draw --bag``, ``score``)."""
import json

from rclpy.serialization import serialize_message
from std_msgs.msg import String

from law_nav import bag


def write_bag(path, episodes):
    """A bag of ``episodes``: [(the /episode dict, its /outcome dict)], one message each in turn."""
    writer = bag.BagWriter(path)
    t = 1_000
    for episode, outcome in episodes:
        for topic, data in (('/episode', episode), ('/outcome', outcome)):
            writer.write(topic, t, serialize_message(String(data=json.dumps(data))))
            t += 1_000
    writer.close()


def pose(x, y, heading):
    return {'x': x, 'y': y, 'heading': heading}


# Two recorded demo-world episodes (no corpus needed): texts and moves of one line each.
DEMO_EPISODES = [
    ({'id': 'mine-1', 'task': 'single', 'map': 'demo', 'start': pose(0, 0, 90), 'goal': pose(3, 0, 90),
      'sentences': ['go forward to the wall'], 'instruction_id': 'mine-1@0'},
     {'id': 'mine-1@0', 'status': 'stopped', 'actions': ['forward'] * 3 + ['stop'],
      'poses': [pose(x, 0, 90) for x in range(4)], 'final_pose': pose(3, 0, 90)}),
    ({'id': 'mine-2', 'task': 'single', 'map': 'demo', 'start': pose(0, 0, 90), 'goal': pose(1, 1, 180),
      'sentences': ['walk to the chair'], 'instruction_id': 'mine-2@1'},
     {'id': 'mine-2@1', 'status': 'max_steps', 'actions': ['forward', 'right', 'forward'],
      'poses': [pose(0, 0, 90), pose(1, 0, 90), pose(1, 0, 180), pose(1, 1, 180)],
      'final_pose': pose(1, 1, 180)}),
]

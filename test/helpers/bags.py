"""Small bags written by hand: /episode and /outcome messages as ``law-nav record`` writes them, for
the readers of recorded runs (``law-nav score``, ``law-nav draw --bag``).

Scoring looks each example up in the corpus by id, so the episodes use real corpus ids with
made-up routes on the demo world (``msg_docs/episode.md``, ``msg_docs/outcome.md``).
"""
import json

from rclpy.serialization import serialize_message
from std_msgs.msg import String

from law_nav import bag

GOAL = {'x': 3, 'y': 0, 'heading': 90}      # the demo world's east end of the blue hall
MISS = {'x': 1, 'y': 0, 'heading': 90}      # two halls short of it


def episode(example, run=1):
    """The /episode dict of ``example`` (a corpus id) in recording run ``run``: demo world, goal GOAL."""
    return {'task': 'single', 'models': 'm', 'decode': 'greedy', 'beam': 1, 'paragraph_start': None,
            'id': example, 'map': 'demo', 'model': 'm/demo', 'start': {'x': 0, 'y': 0, 'heading': 90},
            'goal': GOAL, 'sentences': ['go'], 'sentence_ids': [example],
            'instruction_id': f'{example}@{run}', 'index': 0, 'total': 1}


def outcome(episode, status, final_pose=GOAL):
    """The /outcome dict of ``episode``'s instruction: ``status``, ending at ``final_pose``."""
    return {'id': episode['instruction_id'], 'text': 'go', 'status': status, 'reason': '',
            'actions': ['forward'] * 3, 'poses': [], 'final_pose': final_pose, 'final_seq': 5,
            'sentences': 1, 'replans': 0}


def write_bag(path, messages, storage='mcap'):
    """A bag at ``path`` holding ``messages`` [(topic, dict)] as JSON Strings, in order; return it."""
    writer = bag.BagWriter(path, storage)
    for t, (topic, data) in enumerate(messages, 1):
        writer.write(topic, t, serialize_message(String(data=json.dumps(data))))
    writer.close()
    return path


def runs(path, *episodes):
    """A bag of ``episodes`` [(episode dict, outcome dict or None)], each /episode then its /outcome."""
    messages = []
    for e, out in episodes:
        messages += [('/episode', e)] + ([('/outcome', out)] if out is not None else [])
    return write_bag(path, messages)

def write_episodes(path, episodes):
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

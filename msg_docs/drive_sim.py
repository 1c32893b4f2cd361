#!/usr/bin/env python3
"""Drive the law_nav sim from plain rclpy, using only what msg_docs/ documents.

Start the sim (``ros2 run law_nav sim``), then run ``python3 drive_sim.py [action ...]``. The
script waits for the sim, resets it, sends the actions one at a time and prints each observation,
then the episode summary that ``stop`` produces.
"""
import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
TIMEOUT = 30.0


def describe(obs):
    """One line per observation: seq, action, result, pose and what lies ahead."""
    pose, ahead = obs['pose'], obs['view']['forward']
    sight = 'a wall' if ahead['blocked'] else ', '.join(
        f"{h['floor']} floor/{h['wall']}" + (f" to a {h['item']}" if h['item'] else '')
        for h in ahead['halls'])
    return (f"#{obs['seq']} {obs['last_action'] or '-'}: {obs['result']} "
            f"at ({pose['x']}, {pose['y']}) heading {pose['heading']}; ahead: {sight}")


def main(actions):
    """Reset the sim, then send ``actions``; return 0 on success."""
    rclpy.init()
    node = Node('drive_sim_example')
    latest, summaries = [None], []
    node.create_subscription(String, '/observation',
                             lambda msg: latest.__setitem__(0, json.loads(msg.data)), LATCHED)
    node.create_subscription(String, '/episode_end',
                             lambda msg: summaries.append(json.loads(msg.data)), LATCHED)
    action_pub = node.create_publisher(String, '/action', 10)
    reset = node.create_client(Trigger, '/reset')

    def wait_for(condition, what):
        give_up = time.monotonic() + TIMEOUT
        while not condition() and time.monotonic() < give_up:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not condition():
            raise SystemExit(f'drive_sim: no {what} after {TIMEOUT} s; is the sim running?')

    # Discovery: the sim subscribes to /action, its latched observation is here, /reset is up.
    wait_for(lambda: action_pub.get_subscription_count() > 0 and latest[0] is not None
             and reset.service_is_ready(), 'sim')
    before = latest[0]['seq']
    answer = reset.call_async(Trigger.Request())
    wait_for(answer.done, '/reset answer')
    print('reset:', answer.result().message)
    wait_for(lambda: latest[0]['seq'] > before, 'observation after /reset')
    print(describe(latest[0]))

    for action in actions:
        before = latest[0]['seq']
        action_pub.publish(String(data=action))
        wait_for(lambda seq=before: latest[0]['seq'] > seq, f'observation after {action!r}')
        print(describe(latest[0]))
        if latest[0]['result'] == 'stopped':
            ended = latest[0]['episode']   # a latched older summary may be in the list too
            wait_for(lambda n=ended: any(s['episode'] == n for s in summaries), '/episode_end')
            print('episode_end:', json.dumps(next(s for s in summaries if s['episode'] == ended)))

    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:] or ['forward', 'right', 'forward', 'stop']))

"""Drive a running sim from plain rclpy: send actions, print the observations that come back.

``python -m law_nav_sim.drive forward left forward stop`` prints the current observation, then
one observation per action and each episode summary, as JSON lines.
"""
import argparse
import json
import sys

from law_nav_sim.client import TIMEOUT, connect


def drive(actions, show=print, timeout=TIMEOUT):
    """Send ``actions`` to a running sim one after the other; show and return each observation."""
    with connect(timeout=timeout) as client:
        seen = [client.observation]
        show(json.dumps(client.observation))
        for action in actions:
            seen.append(client.act(action, timeout))
            show(json.dumps(seen[-1]))
            if seen[-1]['result'] == 'stopped':
                summary = client.episode_end(seen[-1]['episode'], timeout)
                show(json.dumps({'episode_end': summary}))
        return seen


def main(argv=None):
    """Command line: drive the running sim with the given actions."""
    parser = argparse.ArgumentParser(prog='python -m law_nav_sim.drive', description=__doc__)
    parser.add_argument('actions', nargs='*', default=['forward', 'right', 'forward', 'stop'],
                        help='action words to send (default: forward right forward stop)')
    parser.add_argument('--timeout', type=float, default=TIMEOUT, help='seconds per wait')
    args = parser.parse_args(argv)
    try:
        drive(args.actions, timeout=args.timeout)
    except TimeoutError as e:
        parser.exit(1, f'{parser.prog}: {e}; is the sim running (ros2 run law_nav sim)?\n')
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""``law-nav up``: start the sim and the planner and keep them running, as the launch file does.

``ros2 launch law_nav law_nav.launch.py`` needs the launch packages of a full Jazzy install; this
command starts the same two nodes, with the same arguments, from any law_nav install. Both run as
separate processes with their output on this terminal, on the environment's ROS_DOMAIN_ID, so
other terminals and programs reach them (publish on /instruction, read /outcome, RViz). Ctrl-C
or SIGTERM stops both; if one of them exits, the other is stopped too and the status is 1.
"""
import argparse
import os
import signal
import sys
import time

from law_nav.options import HelpFormatter
from law_nav.ros.processes import PLANNER, SIM, Child, interrupt, sim_params
from law_nav_sim.interface import DEFAULT_START, DEFAULT_WORLD

POLL = 0.2   # seconds between checks that both nodes still run


def up(world, start, planner_params, show=print):
    """Run the sim and the planner until Ctrl-C, SIGTERM or one of them exits; return the status."""
    children = [Child('sim', SIM, sim_params(world, start), show=True),
                Child('planner', PLANNER, planner_params, show=True)]
    try:
        while True:
            for child in children:
                child.check()
            time.sleep(POLL)
    except KeyboardInterrupt:
        return 0
    except RuntimeError as e:
        show(f'{e}; stopping the other node')
        return 1
    finally:
        for child in children:
            child.stop()


def main(argv=None, prog='law-nav up'):
    """Start both nodes; exit 0 after Ctrl-C or SIGTERM, 1 if a node exited by itself."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--world', default=DEFAULT_WORLD,
                        help='world of the sim: demo, grid, jelly, l or a map file')
    parser.add_argument('--start', type=int, nargs=3, metavar=('X', 'Y', 'HEADING'),
                        default=DEFAULT_START, help='start pose of the sim')
    parser.add_argument('--model', default='',
                        help="planner model folder (default: '', the installed models/default)")
    parser.add_argument('--decode', choices=('greedy', 'beam'), default='greedy',
                        help='planner decoding')
    parser.add_argument('--autostart', action=argparse.BooleanOptionalAction, default=True,
                        help='configure and activate the planner at start-up (lifecycle)')
    args = parser.parse_args(argv)
    params = [f'decode:={args.decode}', f'autostart:={str(args.autostart).lower()}'] + \
        ([f'model:={args.model}'] if args.model else [])
    print(f'{prog}: sim (world {args.world}, start {args.start}) and planner (decode {args.decode}) '
          f'on ROS_DOMAIN_ID {os.environ.get("ROS_DOMAIN_ID", "0")}; Ctrl-C stops both. Try: '
          'python -m law_nav_sim.drive, or publish a std_msgs/String on /instruction', flush=True)
    signal.signal(signal.SIGTERM, interrupt)
    return up(args.world, args.start, params, lambda line: print(f'{prog}: {line}', file=sys.stderr))

"""``law-nav up``: the options; the work is ``law_nav.up``."""
import argparse
import os
import sys

from law_nav import up as library
from law_nav.model_files import member_files
from law_nav.options import HelpFormatter
from law_nav.ros.processes import interrupt_on_signals
from law_nav.up import up
from law_nav_sim.interface import DEFAULT_START, DEFAULT_WORLD


def main(argv=None, prog='law-nav up'):
    """Start both nodes; exit 0 after Ctrl-C or SIGTERM, 1 if a node exited by itself."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--world', default=DEFAULT_WORLD,
                        help='world of the sim: demo, grid, jelly, l or a map file')
    parser.add_argument('--start', type=int, nargs=3, metavar=('X', 'Y', 'HEADING'),
                        default=DEFAULT_START, help='start pose of the sim')
    parser.add_argument('--model', default='',
                        help="planner model folder (default: '', the installed models/default)")
    parser.add_argument('--decode', choices=('beam', 'greedy'), default='beam',
                        help="planner decoding (default: beam, the planner's own default)")
    parser.add_argument('--autostart', action=argparse.BooleanOptionalAction, default=True,
                        help='configure and activate the planner at start-up (lifecycle)')
    args = parser.parse_args(argv)
    if args.model:
        member_files(args.model)   # a bad folder is refused before any node starts (ModelError)
    params = [f'decode:={args.decode}', f'autostart:={str(args.autostart).lower()}'] + \
        ([f'model:={args.model}'] if args.model else [])
    print(f'{prog}: sim (world {args.world}, start {args.start}) and planner (decode {args.decode}) '
          f'on ROS_DOMAIN_ID {os.environ.get("ROS_DOMAIN_ID", "0")}; Ctrl-C stops both. Try: '
          'python -m law_nav_sim.drive, or publish a std_msgs/String on /instruction', flush=True)
    interrupt_on_signals()   # stop the children on Ctrl-C and SIGTERM
    return up(args.world, args.start, params, lambda line: print(f'{prog}: {line}', file=sys.stderr))

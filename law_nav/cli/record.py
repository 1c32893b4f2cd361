"""``law-nav record``: the options; the work is ``law_nav.record``."""
import argparse
import sys

from law_nav import corpus
from law_nav import record as library
from law_nav.bag import BagError
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter, models_and_task
from law_nav.record import record
from law_nav_sim.world import WorldError


def main(argv=None, prog='law-nav record'):
    """Record and report; exit 0 if every example finished, 130 on Ctrl-C, 143 on SIGTERM, else 1."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__,
                                     formatter_class=HelpFormatter)
    models_and_task(parser)
    parser.add_argument('--map', choices=corpus.MAPS, action='append',
                        help='only this test map (repeatable; default: all three)')
    parser.add_argument('--limit', type=int, help='only the first N examples of each map (default: all)')
    parser.add_argument('--decode', choices=('greedy', 'beam'), default='greedy', help='planner decoding')
    parser.add_argument('--beam', type=int, default=10, help='beam width (--decode beam)')
    parser.add_argument('--bag', required=True, help='bag directory to write')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                        help='storage plugin of the bag files')
    parser.add_argument('--split', type=int, default=100,
                        help='finish a storage file after every N episodes (default 100; 0: one per run)')
    parser.add_argument('--resume', action='store_true', help='continue an existing bag')
    args = parser.parse_args(argv)
    try:
        status, lines = record(args)
    except (BagError, ModelError, WorldError) as e:   # bad inputs: nothing was started
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:   # before anything was started or written
        return 130
    for line in lines:
        print(f'{prog}: {line}', file=sys.stderr if status else sys.stdout)
    return status

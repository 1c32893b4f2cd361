"""``law-nav record``: the options; the work is ``law_nav.record``."""
import argparse
import sys

from law_nav import corpus
from law_nav import record as library
from law_nav.bag import BagError
from law_nav.folds import REORIENTS
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter, models_and_task, weight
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
    parser.add_argument('--start-heading', choices=tuple(corpus.START_HEADINGS), default='convention',
                        help='unknown-heading starts, as law-nav evaluate --start-heading: h - 90 (the '
                             'corpus convention, default), h, h + 90 or h + 180')
    parser.add_argument('--reorient', choices=REORIENTS, default='off',
                        help="beam: which instructions the planner may start by turning in place (sent "
                             "as each instruction's \"reorient\"), as law-nav evaluate --reorient")
    parser.add_argument('--speaker', metavar='DIR',
                        help="beam: the planners rerank with the speakers in DIR (per-map folders, as "
                             "law-nav evaluate --speaker; default: none)")
    parser.add_argument('--speaker-weight', type=weight, default=0.0, metavar='W',
                        help="with --speaker: the planner's speaker_weight, a number or 'auto' (the "
                             "weights stored with each speaker)")
    parser.add_argument('--bag', required=True, help='bag directory to write')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                        help='storage plugin of the bag files')
    parser.add_argument('--split', type=int, default=100,
                        help='finish a storage file after every N episodes (default 100; 0: one per run)')
    parser.add_argument('--resume', action='store_true', help='continue an existing bag')
    args = parser.parse_args(argv)
    if args.decode != 'beam' and (args.reorient != 'off' or args.speaker):
        parser.error('--reorient and --speaker need --decode beam')
    if args.speaker_weight == 'sweep':
        parser.error("--speaker-weight sweep is law-nav evaluate's: the planner takes a number or auto")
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

"""``law-nav grid``: the options; the work is ``law_nav.grid``."""
import argparse
import json
import sys

from law_nav import grid as library
from law_nav.corpus import MAPS
from law_nav.grid import PER, RECIPES, grid_jobs, run_grid
from law_nav.options import HelpFormatter, numbers


def names(allowed):
    """Parse comma-separated names out of ``allowed`` ('all': every one)."""
    def parse(text):
        chosen = tuple(allowed) if text == 'all' else tuple(text.split(','))
        unknown = [c for c in chosen if c not in allowed]
        if unknown:
            raise argparse.ArgumentTypeError(f'unknown {", ".join(unknown)}; use {", ".join(allowed)} or all')
        return chosen
    return parse


def main(argv=None, prog='law-nav grid'):
    """Run the grid; print one JSON line {folder: status}; exit 1 if a job failed."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__, formatter_class=HelpFormatter,
                                     epilog='law-nav train options after -- go to every training job, '
                                            'e.g. law-nav grid --out runs -- --members 5 --epochs 12')
    parser.add_argument('--out', required=True, help="the grid's folder (every job's folder is inside)")
    parser.add_argument('--recipes', type=names(RECIPES), default=('full',),
                        help=f'comma-separated: {", ".join(RECIPES)} (Table 2), or all (default: full)')
    parser.add_argument('--seeds', type=numbers, default=(0,), help='comma-separated seeds (default: 0)')
    parser.add_argument('--maps', type=names(MAPS), default=MAPS,
                        help='held-out maps of the vDev folds, comma-separated (default: all)')
    parser.add_argument('--per', choices=PER, default='seed',
                        help='one training job per recipe (its folds and seeds as one batched model), '
                             'per recipe and seed (its three folds as one), or per fold')
    parser.add_argument('--speakers', action='store_true', help="also train each fold's speaker")
    parser.add_argument('--evaluate', type=names(('greedy', 'beam')), default=(),
                        help='also evaluate each recipe and seed on single sentences: greedy, beam or '
                             'both (comma-separated; default: none)')
    parser.add_argument('--limit', type=int, help='only the first N examples in every job (default: all)')
    parser.add_argument('--address', help='a Ray cluster, ray://HOST:10001 (default: $RAY_ADDRESS, '
                                          'else a Ray started here)')
    parser.add_argument('--cpus', type=int, help='CPUs of the Ray started here (default: all)')
    argv = sys.argv[1:] if argv is None else list(argv)
    train = argv[argv.index('--') + 1:] if '--' in argv else []
    args = parser.parse_args(argv[:len(argv) - len(train) - (1 if '--' in argv else 0)])
    if args.per != 'fold' and args.maps != MAPS:
        parser.error('--maps: only with --per fold (the other jobs train all three folds at once)')
    jobs = grid_jobs(args.recipes, args.seeds, args.maps, args.per, tuple(train), args.speakers,
                     args.evaluate, args.limit)

    def report(folder, status):
        print(f'{folder}: {status}', file=sys.stderr, flush=True)
    statuses = run_grid(jobs, args.out, args.address, args.cpus, report)
    print(json.dumps(statuses))
    return 0 if all(s == 'done' for s in statuses.values()) else 1

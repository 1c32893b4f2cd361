"""``law-nav score``: the options; the work is ``law_nav.score``."""
import argparse
import json
import sys

from law_nav import bag
from law_nav import score as library
from law_nav.options import HelpFormatter
from law_nav.score import score
from law_nav_sim.world import WorldError


def main(argv=None, prog='law-nav score'):
    """Print the scores of a bag (one JSON object with --json)."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__,
                                     formatter_class=HelpFormatter)
    parser.add_argument('bag', help='bag directory written by law-nav record or the recorder node')
    parser.add_argument('--predictions',
                        help='write JSON lines {id, map, task, actions, final_pose} (default: none), '
                             'as law-nav evaluate --predictions does')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    args = parser.parse_args(argv)
    try:
        report, rows, unfinished = score(args.bag)
    except (bag.BagError, WorldError) as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    if args.predictions:
        with open(args.predictions, 'w') as out:
            for r in rows:
                out.write(json.dumps({k: r[k] for k in ('id', 'map', 'task', 'actions', 'final_pose')})
                          + '\n')
    if report['task'] is None:   # nothing to score: not a success
        print(f'{prog}: no finished episode in {args.bag}: was it recorded by law-nav record '
              '(the /episode topic carries the goals)?', file=sys.stderr)
        return 1
    if unfinished:
        print(f'{prog}: {len(unfinished)} example(s) without a finished episode, not scored: '
              + ' '.join(unfinished), file=sys.stderr)
    if args.json:
        print(json.dumps(report))
        return 0
    for r in rows:
        print(f'{r["id"]:>8} {r["map"]:<5} {r["status"]:<9} {"ok  " if r["success"] else "miss"} '
              f'hops {r["hops"]} final {tuple(r["final_pose"])}')
    print(f'{report["task"]} {report["decode"]}: accuracy {100 * report["accuracy"]:.2f} on {report["n"]}')
    for m, r in report['per_map'].items():
        print(f'  {m}: {100 * r["accuracy"]:.2f} on {r["n"]}')
    print('  within ' + ' '.join(f'{d}: {100 * v:.2f}' for d, v in report['within'].items()))
    return 0

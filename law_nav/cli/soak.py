"""``law-nav soak``: the options; the work is ``law_nav.soak``."""
import argparse
import json
import sys
import time
from pathlib import Path

from law_nav import reliability
from law_nav import soak as library
from law_nav.options import HelpFormatter
from law_nav.soak import PARTS, command_line, run


def main(argv=None, prog='law-nav soak'):
    """Run and write the page; exit 1 if an outcome was lost or doubled, or a fault not survived."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--models', default='models/vdev',
                        help='folder of per-map model folders (the planner uses <models>/<map>)')
    parser.add_argument('--map', default='l', help='corpus map whose sentences and paragraphs are followed')
    parser.add_argument('-n', type=int, default=10_000, help='soak instructions')
    parser.add_argument('--burst', type=int, default=1000, help='instructions per busy policy in the burst')
    parser.add_argument('--faults', type=int, default=20, help='times each fault is injected')
    parser.add_argument('--record-limit', type=int, default=6, help='examples per killed recording')
    parser.add_argument('--only', nargs='+', choices=PARTS, default=list(PARTS), help='run only these parts')
    parser.add_argument('--seed', type=int, default=0, help='random seed (order, garbage, kill points)')
    parser.add_argument('--out', default='docs/RELIABILITY.md', help='page to write')
    parser.add_argument('--json', action='store_true', help='also print the results as one JSON object')
    parser.add_argument('--results', help='also write the results as JSON to this file (default: none)')
    args = parser.parse_args(argv)

    def progress(done, total):
        if done % 500 == 0 or done == total:
            print(f'{prog}: soak {done}/{total}', file=sys.stderr, flush=True)
    try:
        results = run(args, progress)
    except (RuntimeError, TimeoutError) as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    Path(args.out).write_text(reliability.markdown(results, command_line(args), time.strftime('%Y-%m-%d')))
    if args.results:
        Path(args.results).write_text(json.dumps(results))
    if args.json:
        print(json.dumps(results))
    return 0 if reliability.held(results) else 1

"""``law-nav replay``: the options; the work is ``law_nav.replay``."""
import argparse
import json

from law_nav import corpus
from law_nav import replay as library
from law_nav.options import HelpFormatter
from law_nav.replay import replay_all
from law_nav_sim.world import WorldError


def main(argv=None, prog='law-nav replay'):
    """Print the replay report (text, or one JSON object with --json)."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--start-policy', default='right', choices=corpus.START_POLICIES,
                        help='how an unknown (-1) start heading is resolved (default: right)')
    args = parser.parse_args(argv)
    try:
        report = replay_all(args.start_policy)
    except WorldError as e:
        parser.exit(1, f'{prog}: {e}\n')
    if args.json:
        print(json.dumps(report))
        return 0
    for name, r in report.items():
        print(f'{name}: {r["pass"]} pass, {r["fail"]} fail')
        for i, why in r['reasons'].items():
            print(f'  {i}: {why}')
    return 0

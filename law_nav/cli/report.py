"""``law-nav report``: the options; the work is ``law_nav.report`` (measure, then render)."""
import argparse
import json
import os
from pathlib import Path

import torch

from law_nav import pictures
from law_nav import report as library
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter
from law_nav.report.measure import measure, measure_ablations, measure_headline
from law_nav.report.plan import PROTOCOLS
from law_nav.report.render import render, update_readme


def main(argv=None, prog='law-nav report'):
    """Measure everything and write the markdown and the raw JSON."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--models', default='models', help='folder holding vdev/, vtest/, default/')
    parser.add_argument('--out', default='docs/RESULTS.md', help='the Markdown report to write')
    parser.add_argument('--json-out', default='docs/results.json', help='the measurements, as JSON')
    parser.add_argument('--limit', type=int,
                        help='smoke run: only the first N examples per map (default: all)')
    parser.add_argument('--readme', default='README.md', help="file whose Table 1 block is updated")
    parser.add_argument('--jobs', type=int, default=2, help='evaluations run in parallel processes')
    parser.add_argument('--protocol', choices=PROTOCOLS, action='append',
                        help='measure only this protocol (repeatable; default: all); the others come '
                             'from --json-out')
    parser.add_argument('--figures', help="folder for the figures, linked from --out (default: 'figures' "
                                         'beside --out: docs/figures)')
    parser.add_argument('--no-figures', action='store_true', help='draw no figures')
    parser.add_argument('--headline', action='store_true',
                        help='measure only the headline (from any start heading); everything else '
                             'comes from --json-out')
    parser.add_argument('--from-json', action='store_true',
                        help='evaluate nothing: render --out from the measurements in --json-out, '
                             'with Table 2\'s training status and the figures redone')
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    previous = json.loads(Path(args.json_out).read_text()) if Path(args.json_out).exists() else None
    if (args.from_json or args.headline) and previous is None:
        parser.error(f'--from-json and --headline: {args.json_out} does not exist')
    try:
        if args.from_json or args.headline:
            results = {**previous, 'ablations': measure_ablations(args.models, [], {}, None, previous)}
            if args.headline:
                results['headline'] = measure_headline(args.models, args.limit, args.jobs)
        else:
            results = measure(args.models, args.limit, args.jobs, tuple(args.protocol or PROTOCOLS),
                              previous)
        where = Path(args.figures or Path(args.out).parent / 'figures')
        figures = [] if args.no_figures else pictures.report_figures(
            args.models, where, os.path.relpath(where, Path(args.out).parent),
            per_map=min(args.limit or 40, 40))
    except ModelError as e:
        parser.exit(1, f'{prog}: {e}\n')
    results['figures'] = figures
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json_out).write_text(json.dumps(results, indent=1) + '\n')
    Path(args.out).write_text(render(results, args.models))
    readme = ' and the Table 1 block of ' + args.readme if update_readme(args.readme, results) else ''
    print(f'wrote {args.out} and {args.json_out}{readme}')
    return 0

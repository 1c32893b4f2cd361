"""``law-nav soak``: soak, burst and fault runs through the real processes; writes docs/RELIABILITY.md.

The figures come from ``law_nav.reliability`` (what each run does is described there and in the
page it writes). The defaults are the long runs; the test suite runs short ones.
"""
import json
import os
import sys
import tempfile
from pathlib import Path

from law_nav import reliability

PARTS = ('soak', 'burst', 'faults')


def command_line(args):
    """The command that regenerates the page with these options."""
    line = f'nice -n 2 law-nav soak --map {args.map} -n {args.n} --burst {args.burst} --faults {args.faults}'
    line += f' --record-limit {args.record_limit}'
    line += f' --models {args.models}' if args.models != 'models/vdev' else ''
    line += f' --only {" ".join(args.only)}' if args.only != list(PARTS) else ''
    return line + f' --out {args.out}'


def run(args, progress=None):
    """Run the chosen parts (several at once, each in a child process); return the results dict."""
    if len(args.only) > 1:
        return run_parts(args)
    model = str(Path(args.models) / args.map)
    results = {}
    if 'soak' in args.only:
        results['soak'] = reliability.soak(model, args.map, args.n, args.seed, progress=progress)
    if 'burst' in args.only:
        results['burst'] = reliability.burst(model, args.map, args.burst, seed=args.seed)
    if 'faults' in args.only:
        results['faults'] = {
            'sim': reliability.fault_sim(model, args.map, args.faults, args.seed),
            'planner': reliability.fault_planner(model, args.map, args.faults, args.seed),
            'record': reliability.fault_record(args.models, args.map, args.faults, args.record_limit,
                                               args.seed)}
    return results


def run_parts(args):
    """Each part as ``law-nav soak --only PART --results FILE`` in parallel; merge their results."""
    with tempfile.TemporaryDirectory(prefix='law_nav_soak_') as d:
        files = [Path(d) / f'{part}.json' for part in args.only]
        same = ['--models', args.models, '--map', args.map, '-n', str(args.n), '--burst', str(args.burst),
                '--faults', str(args.faults), '--record-limit', str(args.record_limit),
                '--seed', str(args.seed), '--out', os.devnull]
        commands = [[sys.executable, '-m', 'law_nav.cli', 'soak', '--only', part, '--results', str(f), *same]
                    for part, f in zip(args.only, files)]
        reliability.in_parallel(commands, 1 + int(os.environ.get('ROS_DOMAIN_ID') or os.getpid() % 90))
        results = {}
        for part, f in zip(args.only, files):
            if not f.exists():
                raise RuntimeError(f'the {part} part wrote no results (see its output above)')
            results.update(json.loads(f.read_text()))
        return results

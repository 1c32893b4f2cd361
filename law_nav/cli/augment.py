"""``law-nav augment``: synthetic training instructions from a fold's speaker (``law_nav.augment``).

Samples --count routes on the training maps of the fold, or on --generated SAIL-like worlds (and
their mirror images), shaped like its training routes, and describes each with the speaker (greedy,
or --sample). Writes JSON lines of (map, start, tokens, actions) for ``law-nav train --synthetic FILE``.
"""
import argparse
import json
import sys

import torch

from law_nav import augment
from law_nav.corpus import MAPS
from law_nav.folds import PROTOCOLS
from law_nav.options import HelpFormatter, parse_fold_args


def main(argv=None, prog='law-nav augment'):
    """Write the synthetic examples; print one JSON line with their count and mean length."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--speaker', required=True, help="the fold's speaker folder (law-nav train-speaker)")
    parser.add_argument('--protocol', choices=PROTOCOLS, default='vdev', help='which folds (law-nav train)')
    parser.add_argument('--held-out', choices=MAPS,
                        help='test map (vdev, vtest; default: none, required there)')
    parser.add_argument('--count', type=int, required=True, help='synthetic examples to write')
    parser.add_argument('--seed', type=int, default=0, help='seed of the routes and of --sample')
    parser.add_argument('--sample', action='store_true',
                        help='draw each word from the speaker (default: its most probable word)')
    parser.add_argument('--mirror', action=argparse.BooleanOptionalAction, default=True,
                        help='also sample routes on the mirror images of the training maps')
    parser.add_argument('--generated', type=int, default=0, metavar='N',
                        help='walk the routes on N generated SAIL-like worlds, gen-0 ... gen-<N-1> '
                             '(law_nav_sim.generated), instead of the training maps (default: 0, the '
                             'training maps)')
    parser.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    parser.add_argument('--out', required=True, help='the JSON-lines file to write')
    args = parse_fold_args(parser, argv)
    if args.count < 1:
        parser.error('--count must be at least 1')
    if args.generated < 0:
        parser.error('--generated must be at least 0')
    torch.set_num_threads(args.threads)
    try:
        records = augment.synthesize(args.speaker, args.protocol, args.held_out, args.count, args.seed,
                                     args.sample, args.mirror, args.generated)
    except ValueError as e:   # a speaker of another fold, no corpus: a data problem, not usage
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    augment.write(args.out, records)
    print(json.dumps({'examples': len(records), 'maps': sorted({r['map'] for r in records}),
                      'mean_words': sum(len(r['tokens']) for r in records) / len(records),
                      'mean_actions': sum(len(r['actions']) for r in records) / len(records)}))
    return 0

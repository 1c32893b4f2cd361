"""``law-nav bench``: the options; the work is ``law_nav.bench``."""
import argparse
import json
import os
import sys
import time

import torch

from law_nav import bench as library
from law_nav.bench import (
    bench_decode,
    bench_evaluate,
    bench_scaling,
    bench_train,
    profile_training,
    shipped_training,
    store,
)
from law_nav.options import HelpFormatter, numbers


def main(argv=None, prog='law-nav bench'):
    """Print one JSON object with the measurements."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__,
                                     formatter_class=HelpFormatter)
    parser.add_argument('--models', default='models/vdev', help='per-map model folders to decode with')
    parser.add_argument('--sentences', type=int, default=200, help='sentences to decode')
    parser.add_argument('--epochs', type=int, default=20, help="the recipe's epochs, for the estimate")
    parser.add_argument('--members', type=int, default=10, help='members per fold trained and timed')
    parser.add_argument('--train-steps', type=int, default=20, help='training steps timed per rate')
    parser.add_argument('--skip-train', action='store_true', help='time decoding only')
    parser.add_argument('--train-only', action='store_true', help='time training only')
    parser.add_argument('--profile', type=int, metavar='STEPS',
                        help="print torch.profiler's table of STEPS training steps of the three vDev "
                             'folds as one batched model, and nothing else (default: no profile)')
    parser.add_argument('--skip-evaluate', action='store_true',
                        help='skip law-nav evaluate of all 3,237 sentences')
    parser.add_argument('--sizes', type=numbers, default=(100, 1000, 3237),
                        help='scaling: numbers of sentences decoded (comma-separated; default: '
                             '100,1000,3237)')
    parser.add_argument('--ensembles', type=numbers, default=(1, 5, 10, 20),
                        help='scaling: ensemble sizes (default: 1,5,10,20)')
    parser.add_argument('--scaling-sentences', type=int, default=300,
                        help='scaling: sentences decoded at each ensemble size')
    parser.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    parser.add_argument('--out', help='also store the measurements in this JSON file, replacing the keys '
                                      "measured and keeping the others (e.g. docs/bench.json's 'planner'; "
                                      'default: print only)')
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.profile:
        print(profile_training(members=args.members, steps=args.profile))
        return 0
    result = {'threads': args.threads,
              'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()),
              'command': ' '.join(['law-nav bench', *(sys.argv[2:] if argv is None else argv)]),
              'load_average_at_start': os.getloadavg(),
              'shipped_training': shipped_training(args.models)}
    if not args.train_only:
        result['decode'] = bench_decode(args.models, args.sentences)
        if not args.skip_evaluate:
            result['evaluate_all_sentences'] = bench_evaluate(args.models)
        result['scaling'] = bench_scaling(args.models, args.sizes, args.ensembles, args.scaling_sentences)
    if not args.skip_train:
        result['train'] = bench_train(args.train_steps, args.members, args.epochs)
    print(json.dumps(result, indent=1))
    if args.out:
        store(args.out, result)
    return 0

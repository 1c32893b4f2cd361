"""``law-nav train``: the options; the work is ``law_nav.train``."""
import json

import torch

from law_nav import augment, train, train_command
from law_nav.options import parse_fold_args
from law_nav.weights import MAX_SIZE


def main(argv=None, prog='law-nav train'):
    """Train the folds; write ``member-NN.pt`` files, ``train.jsonl`` and ``fold.json`` per fold."""
    parser = train.options(prog)
    args = parse_fold_args(parser, argv)
    if not 0 < args.buckets <= MAX_SIZE:
        parser.error(f'--buckets must be in 1..{MAX_SIZE}, not {args.buckets}')
    if args.held_out == 'all' and args.protocol == 'default':
        parser.error('--held-out all: the default protocol holds no map out')
    if args.synthetic and (args.held_out == 'all' or args.seeds):
        parser.error('--synthetic belongs to one fold: not with --held-out all or --seeds')
    if args.synthetic:   # a file that cannot be read is one line, before any training starts
        try:
            augment.read_synthetic(args.synthetic, augment.training_maps(args.protocol, args.held_out,
                                                                         args.seed))
        except OSError as e:
            parser.exit(1, f'{prog}: --synthetic {args.synthetic}: {e.strerror}\n')
        except ValueError as e:   # a bad line: the message names the file and line
            parser.exit(1, f'{prog}: --synthetic {e}\n')
    torch.set_num_threads(args.threads)
    shown = ('protocol', 'held_out', 'lang', 'train', 'validation', 'train_seconds')
    for record in train_command.run(args).values():
        print(json.dumps({k: record[k] for k in shown}
                         | {'valid_accuracy': [m['valid_accuracy'] for m in record['members']]}))
    return 0

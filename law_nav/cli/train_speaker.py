"""``law-nav train-speaker``: fit a speaker P(words | route) on one fold, for pragmatic reranking.

The folds are the follower's (``law-nav train``: same protocol, held-out map, seed and validation
split, validation minus copies of training sentences, mirror images of the training sentences). Each
member keeps its epoch of lowest validation NLL per word; training stops after --epochs, or once no member has
improved for --patience epochs. Writes ``speaker-NN.pt``, ``train.jsonl`` and ``fold.json``; use the
folder with ``law-nav evaluate --decode beam --speaker DIR``.
"""
import argparse
import json
import time
from pathlib import Path

import torch

from law_nav import corpus, speaker, train_speaker
from law_nav.corpus import MAPS
from law_nav.folds import PROTOCOLS, VALIDATION_SPLITS, fold_sets
from law_nav.options import HelpFormatter, parse_fold_args


def main(argv=None, prog='law-nav train-speaker'):
    """Train one fold's speaker; print one JSON line with each member's best epoch."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--protocol', choices=PROTOCOLS, default='vdev', help='which folds (law-nav train)')
    parser.add_argument('--held-out', choices=MAPS,
                        help='test map (vdev, vtest; default: none, required there)')
    parser.add_argument('--lang', choices=tuple(corpus.LANGUAGES), default='en', help='instruction language')
    parser.add_argument('--out', required=True, help='folder for speaker-NN.pt, train.jsonl, fold.json')
    parser.add_argument('--members', type=int, default=2, help='speakers in the ensemble')
    parser.add_argument('--epochs', type=int, default=30, help='most training epochs')
    parser.add_argument('--patience', type=int, default=3,
                        help='stop once no member has improved its validation NLL for this many epochs')
    parser.add_argument('--batch', type=int, default=16, help='examples per member per step')
    parser.add_argument('--lr', type=float, default=1e-3, help='Adam learning rate')
    parser.add_argument('--dropout', type=float, default=0.3, help='dropout rate')
    parser.add_argument('--hidden', type=int, default=100, help='LSTM hidden size')
    parser.add_argument('--emb', type=int, default=64, help='word embedding size')
    parser.add_argument('--mirror', action=argparse.BooleanOptionalAction, default=True,
                        help="also train on the training sentences' mirror images")
    parser.add_argument('--seed', type=int, default=0, help="seed of the split (the follower's) and init")
    parser.add_argument('--validation-split', choices=VALIDATION_SPLITS, default='paragraphs',
                        help="which sentences of the training maps validate (law-nav train's option)")
    parser.add_argument('--limit', type=int, help='only the first N train/validation examples (default: all)')
    parser.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    parser.add_argument('--quiet', action='store_true', help='no line per epoch')
    args = parse_fold_args(parser, argv)
    torch.set_num_threads(args.threads)
    train_set, valid_set = fold_sets(args.protocol, args.held_out, args.seed, args.lang,
                                     args.limit, args.mirror, args.validation_split)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob(speaker.FILES):
        old.unlink()
    t0 = time.time()
    with open(out / 'train.jsonl', 'w') as log:
        model, vocab, meta = train_speaker.fit(
            train_set, valid_set, {'emb': args.emb, 'hidden': args.hidden, 'dropout': args.dropout},
            args.members, args.epochs, args.batch, args.lr, args.seed, args.patience, log, args.quiet)
    fold = {'protocol': args.protocol, 'held_out': args.held_out, 'lang': args.lang,
            'train': len(train_set), 'validation': len(valid_set), 'train_seconds': time.time() - t0,
            'options': {k: v for k, v in vars(args).items() if k not in ('out', 'quiet')}}
    train_speaker.write_fold(out, model, vocab, meta, fold)
    print(json.dumps({k: fold[k] for k in ('protocol', 'held_out', 'train', 'validation', 'train_seconds')}
                     | {'epochs': [m['epoch'] for m in meta], 'valid_nll': [m['valid_nll'] for m in meta]}))
    return 0

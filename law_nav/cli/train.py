"""``law-nav train``: the options; the work is ``law_nav.train``."""
import json
import time
from pathlib import Path

import torch

from law_nav import augment
from law_nav.checkpoint import save_member
from law_nav.folds import (
    FOLD_FILE,
    fold_data,
    paragraph_pairs,
    with_mirror_images,
    with_start_headings,
    without_copies_of,
)
from law_nav.options import parse_fold_args
from law_nav.train import members_of, options, train
from law_nav.weights import MAX_SIZE


def main(argv=None, prog='law-nav train'):
    """Train one fold; write ``member-NN.pt`` files, ``train.jsonl`` and ``fold.json`` into --out."""
    parser = options(prog)
    args = parse_fold_args(parser, argv)
    if not 0 < args.buckets <= MAX_SIZE:
        parser.error(f'--buckets must be in 1..{MAX_SIZE}, not {args.buckets}')
    torch.set_num_threads(args.threads)
    train_set, valid_set = fold_data(args.protocol, args.held_out, args.seed, lang=args.lang)
    if args.limit:
        train_set, valid_set = train_set[:args.limit], valid_set[:args.limit]
    valid_set = without_copies_of(valid_set, train_set)
    built, skipped = paragraph_pairs(train_set, args.lang) if args.paragraph_pairs else ([], 0)
    pairs = {'paragraph_pairs': len(built),
             'paragraph_pairs_skipped': skipped} if args.paragraph_pairs else {}
    if args.start_headings == 'all':
        train_set, valid_set = with_start_headings(train_set), with_start_headings(valid_set)
    train_set = train_set + built           # from the corpus start heading only
    if args.mirror:
        train_set = with_mirror_images(train_set)
    try:
        synthetic = augment.read_synthetic(args.synthetic, augment.training_maps(
            args.protocol, args.held_out, args.seed)) if args.synthetic else []
    except OSError as e:
        parser.exit(1, f'{prog}: --synthetic {args.synthetic}: {e.strerror}\n')
    except ValueError as e:   # a bad line: the message names the file and line
        parser.exit(1, f'{prog}: --synthetic {e}\n')
    train_set += synthetic
    config = {'emb': args.emb, 'hidden': args.hidden, 'dropout': args.dropout,
              'aligner': args.aligner, 'encoder': args.encoder, 'init': args.init,
              'head': args.head, 'words': args.words,
              'buckets': args.buckets if args.words == 'chargram' else 0}
    first, last = args.member_range or (0, args.members)
    start = members_of(args.init_from, first, last) if args.init_from else None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob('member-*.pt'):
        old.unlink()
    t0 = time.time()
    with open(out / 'train.jsonl', 'w') as log:
        model, vocab, meta = train(train_set, valid_set, config, last - first, args.epochs, args.batch,
                                   args.lr, args.weight_decay, args.unk_rate, args.seed, log,
                                   not args.quiet, args.loss_per, first, start)
    fold = {'protocol': args.protocol, 'held_out': args.held_out, 'lang': args.lang,
            'train': len(train_set), 'synthetic': len(synthetic), 'validation': len(valid_set), **pairs,
            'train_seconds': time.time() - t0,
            'options': {k: v for k, v in vars(args).items() if k not in ('out', 'quiet')}}
    for m in range(last - first):
        save_member(out / f'member-{first + m:02d}.pt', model, m, vocab, {**fold, **meta[m]})
    (out / FOLD_FILE).write_text(json.dumps({**fold, 'members': meta}, indent=1) + '\n')
    shown = ('protocol', 'held_out', 'lang', 'train', 'validation', 'train_seconds')
    print(json.dumps({k: fold[k] for k in shown}
                     | {'valid_accuracy': [m_['valid_accuracy'] for m_ in meta]}))
    return 0

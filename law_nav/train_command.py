"""``law-nav train`` as library code: the folds and seeds its options name, and what it writes.

Each fold's examples (mirror images, paragraph pairs, synthetic ones) and folder; the training
itself is ``law_nav.train``.
"""
import json
import time
from pathlib import Path

from law_nav import augment
from law_nav.checkpoint import load_member, save_member
from law_nav.corpus import MAPS
from law_nav.folds import (
    FOLD_FILE,
    fold_data,
    paragraph_pairs,
    with_mirror_images,
    with_start_headings,
    without_copies_of,
)
from law_nav.train import Fold, model_config, train_folds


def members_of(folder, first, last):
    """(config, words, states) of members ``first`` ... ``last - 1`` in ``folder`` (--init-from)."""
    loaded = [load_member(Path(folder) / f'member-{m:02d}.pt') for m in range(first, last)]
    if any(c != loaded[0][0] or w != loaded[0][1] for c, w, _, _ in loaded):
        raise ValueError(f'--init-from {folder}: its members disagree in config or vocabulary')
    return loaded[0][0], loaded[0][1], [state for _, _, state, _ in loaded]


def fold_examples(args, held_out, seed):
    """(train set, validation set, what fold.json says of them) of one fold of ``law-nav train``."""
    train_set, valid_set = fold_data(args.protocol, held_out, seed, lang=args.lang,
                                     validation_split=args.validation_split)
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
    synthetic = augment.read_synthetic(args.synthetic, augment.training_maps(
        args.protocol, held_out, seed)) if args.synthetic else []
    train_set += synthetic
    return train_set, valid_set, {'protocol': args.protocol, 'held_out': held_out, 'lang': args.lang,
                                  'validation_split': args.validation_split,
                                  'train': len(train_set), 'synthetic': len(synthetic),
                                  'validation': len(valid_set), **pairs}


def fold_folders(args):
    """{(held-out map, seed): folder} of a ``law-nav train`` run.

    --out itself for one fold and seed, else --out/<map> for --held-out all and --out/seed-<S>/...
    for several seeds.
    """
    maps = MAPS if args.held_out == 'all' else (args.held_out,)
    out = Path(args.out)
    return {(name, seed): out / (f'seed-{seed}' if args.seeds else '') /
            (name if args.held_out == 'all' else '') for seed in args.seeds or (args.seed,) for name in maps}


def run(args):
    """``law-nav train``: every fold and seed of ``args`` as one batched model; {folder: its record}.

    Each fold's folder is written as a training of that fold alone writes it (``member-NN.pt``,
    ``train.jsonl``, ``fold.json``; its options are those of the lone command).
    """
    config = model_config(args)
    folders = fold_folders(args)
    init = {key: Path(args.init_from) / folder.relative_to(args.out) for key, folder in folders.items()} \
        if args.init_from else {}
    jobs = []
    for (name, seed), folder in folders.items():
        train_set, valid_set, record = fold_examples(args, name, seed)
        start = members_of(init[name, seed], 0, args.members) if args.init_from else None
        options = {k: v for k, v in vars(args).items() if k not in ('out', 'quiet')}
        jobs.append((folder, Fold(train_set, valid_set, seed, args.members, start,
                                  name='' if len(folders) == 1 else f'{folder.relative_to(args.out)}'),
                     {**record, 'options': {**options, 'held_out': name, 'seed': seed, 'seeds': None}}))
    for folder, _, _ in jobs:
        folder.mkdir(parents=True, exist_ok=True)
        for old in folder.glob('member-*.pt'):
            old.unlink()
    t0 = time.time()
    logs = [open(folder / 'train.jsonl', 'w') for folder, _, _ in jobs]
    try:
        for (_, fold, _), log in zip(jobs, logs):
            fold.log = log
        trained = train_folds([fold for _, fold, _ in jobs], config, args.epochs, args.batch, args.lr,
                              args.weight_decay, args.unk_rate, not args.quiet, args.loss_per,
                              args.feature_dropout)
    finally:
        for log in logs:
            log.close()
    written = {}
    for (folder, _, record), (model, vocab, meta) in zip(jobs, trained):
        record = {**record, 'train_seconds': time.time() - t0}
        for m in range(model.members):
            save_member(folder / f'member-{m:02d}.pt', model, m, vocab, {**record, **meta[m]})
        (folder / FOLD_FILE).write_text(json.dumps({**record, 'members': meta}, indent=1) + '\n')
        written[folder] = {**record, 'members': meta}
    return written

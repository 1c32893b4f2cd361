"""``law-nav train``: fit an M-member ensemble as one batched model (NLL, Adam, dropout, early stopping).

Folds and their protocols (vdev, vtest, default) are ``law_nav.folds``.
Each member trains on its own shuffle of the data and keeps its own best epoch by greedy
validation accuracy (the task metric, not log-likelihood). One JSON line per epoch is logged
(train.jsonl); fold.json records the options and each member's chosen epoch.
``--mirror`` (on by default) adds the mirror image of every training sentence: its map reflected
left-right and the words and actions ``left`` and ``right`` swapped (``corpus.mirror``).
The option defaults are the configuration of the shipped vDev models (docs/EXPERIMENTS.md).
"""
import argparse
import json
import time
from pathlib import Path

import torch
import torch.nn.functional as F

from law_nav import corpus, greedy
from law_nav import progress as progress_bar
from law_nav.batch import Data, Table, member_seed
from law_nav.checkpoint import load_member
from law_nav.corpus import MAPS
from law_nav.folds import (
    PROTOCOLS,
)
from law_nav.model import LAW, Config
from law_nav.options import HelpFormatter
from law_nav.policy import Vocabulary


def loss_per_member(model, table, tokens, lengths, rows, targets, per='step', noise=None):
    """Mean NLL of the gold actions, -log P(a*_t | y_t, x_1:N) (eq. 11), one value per member (M,).

    ``per='step'`` averages over all real steps of the batch; ``per='sentence'`` first averages
    within each sentence, so every sentence weighs the same whatever its length. ``noise``: the
    members' dropout masks (``Data.noise``), else the model's own dropout.
    """
    logits = model(tokens, lengths, table.features[rows], noise)
    nll = F.cross_entropy(logits.flatten(0, 2), targets.flatten().clamp(min=0), reduction='none')
    real = (targets >= 0).float()
    nll = nll.view_as(real) * real
    if per == 'sentence':
        return (nll.sum(2) / real.sum(2).clamp(min=1)).mean(1)
    return nll.sum((1, 2)) / real.sum((1, 2))


def accuracy_per_member(model, table, data, members):
    """Greedy single-sentence accuracy of each member on ``data`` (final x, y and heading exact)."""
    model.eval()
    rows = greedy.greedy_rows(model, table, data)
    model.train()
    return (rows == data.goal).float().mean(1)


def initial_member(config, seed):
    """One member's initial weights, drawn from ``seed`` alone (a state dict with members = 1)."""
    torch.manual_seed(seed)
    return LAW(config, 1).member_state(0)


def train(train_set, valid_set, config, members=10, epochs=20, batch=2, lr=1e-3, weight_decay=0.0,
          unk_rate=0.1, seed=0, log=None, progress=True, loss_per='step', first=0, start=None):
    """Train; return (model holding each member's best epoch, vocabulary, per-member meta).

    The members are numbers ``first`` ... ``first + members - 1`` of the ensemble. Each draws its
    random numbers from its own seed (``member_seed``) and its updates do not depend on the others,
    so an ensemble trained in slices (``--member-range``) matches one run, up to float rounding.
    ``start`` = (config, words, member states) of trained members to go on from (``--init-from``):
    they must have this fold's vocabulary; epoch 0 (the start itself) is then a candidate too, and
    each member's meta keeps its ``start_valid_accuracy``.
    """
    ids = range(first, first + members)
    gens = [torch.Generator().manual_seed(member_seed(seed, m)) for m in ids]
    vocab = Vocabulary.build((e.tokens for e in train_set), buckets=config.get('buckets', 0))
    config = Config(**{**config, 'vocab_size': len(vocab)})
    if start is not None and (start[0] != config or start[1] != vocab.words[2:]):
        raise ValueError('--init-from: the members were trained with another config or vocabulary '
                         'than this fold and these options give')
    table = Table()
    data, valid = Data(train_set, vocab, table), Data(valid_set, vocab, table)
    states = start[2] if start else [initial_member(config, member_seed(seed, m)) for m in ids]
    model = LAW.stack(config, states).train()
    torch.manual_seed(seed)
    opt = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)
    best = [-1.0] * members
    best_state = {k: v.clone() for k, v in model.state_dict().items()}
    meta = [{} for _ in range(members)]
    if start:                                               # epoch 0: the members as given
        best = accuracy_per_member(model, table, valid, members).tolist()
        meta = [{'epoch': 0, 'valid_accuracy': a, 'member': first + m} for m, a in enumerate(best)]
        if progress:
            progress_bar.write(f'epoch 0 valid {sum(best) / members:.4f}')
    started = [dict(m) for m in meta]
    for epoch in range(1, epochs + 1):
        t0, total, per_member = time.time(), 0.0, torch.zeros(members)
        batches = data.bucketed(gens, batch)
        steps = len(batches)
        shown = progress_bar.bar(batches, f'epoch {epoch}', unit='batch') if progress else batches
        for s, index in enumerate(shown):
            tokens, lengths, rows, targets = data.batch(index, unk_rate, gens)
            noise = data.noise(config, gens, batch, tokens.shape[2], rows.shape[-1]) \
                if config.dropout else None
            losses = loss_per_member(model, table, tokens, lengths, rows, targets, loss_per, noise)
            loss = losses.sum()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() / members
            per_member += losses.detach()
            if progress and s % 50 == 0:
                shown.set_postfix(loss=f'{total / (s + 1):.4f}', refresh=False)
        train_time = time.time() - t0
        acc = accuracy_per_member(model, table, valid, members).tolist()
        for m, a in enumerate(acc):
            if a > best[m]:
                best[m] = a
                state = model.state_dict()
                for k in best_state:
                    best_state[k][m] = state[k][m]
                meta[m] = {'epoch': epoch, 'valid_accuracy': a, 'member': first + m}
        record = {'epoch': epoch, 'loss': total / steps, 'valid_accuracy': sum(acc) / members,
                  'valid_accuracy_members': acc, 'loss_members': (per_member / steps).tolist(),
                  'train_seconds': train_time,
                  'seconds': time.time() - t0}
        if progress:
            progress_bar.write(f'epoch {epoch} loss {record["loss"]:.4f} valid '
                               f'{record["valid_accuracy"]:.4f} ({record["seconds"]:.1f}s)')
        if log is not None:
            log.write(json.dumps(record) + '\n')
            log.flush()
    model.load_state_dict(best_state)
    if start:
        meta = [{**m, 'start_valid_accuracy': s['valid_accuracy']} for m, s in zip(meta, started)]
    return model, vocab, meta


def member_range(text):
    """Parse ``A:B`` (0 <= A < B) for --member-range."""
    try:
        first, last = (int(v) for v in text.split(':'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected A:B with whole numbers, not {text!r}') from None
    if not 0 <= first < last:
        raise argparse.ArgumentTypeError(f'expected 0 <= A < B, not {text!r}')
    return first, last


def members_of(folder, first, last):
    """(config, words, states) of members ``first`` ... ``last - 1`` in ``folder`` (--init-from)."""
    loaded = [load_member(Path(folder) / f'member-{m:02d}.pt') for m in range(first, last)]
    if any(c != loaded[0][0] or w != loaded[0][1] for c, w, _, _ in loaded):
        raise ValueError(f'--init-from {folder}: its members disagree in config or vocabulary')
    return loaded[0][0], loaded[0][1], [state for _, _, state, _ in loaded]


def options(prog='law-nav train'):
    """The command line parser of ``law-nav train`` (``law-nav report`` writes commands with it)."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=HelpFormatter)
    parser.add_argument('--protocol', choices=PROTOCOLS, default='vdev', help='which folds (see above)')
    parser.add_argument('--held-out', choices=MAPS,
                        help='test map (vdev, vtest; default: none, required there)')
    parser.add_argument('--lang', choices=tuple(corpus.LANGUAGES), default='en',
                        help='instruction language: en (SingleSentence.xml) or zh (the Mandarin '
                             'translation, one token per character); stored in every member file')
    parser.add_argument('--out', required=True, help='folder for member-NN.pt and train.jsonl')
    parser.add_argument('--members', type=int, default=10, help='ensemble size')
    parser.add_argument('--member-range', type=member_range, metavar='A:B',
                        help='train only members A ... B-1 of the ensemble (default: 0:MEMBERS); '
                             'slices trained apart and joined by law-nav merge equal one run')
    parser.add_argument('--epochs', type=int, default=20, help='training epochs')
    parser.add_argument('--batch', type=int, default=2, help='examples per member per step')
    parser.add_argument('--lr', type=float, default=1e-3, help='Adam learning rate')
    parser.add_argument('--weight-decay', type=float, default=0.0, help='Adam weight decay')
    parser.add_argument('--loss-per', default='step', choices=('step', 'sentence'),
                        help='average the NLL over all steps of a batch, or per sentence first')
    parser.add_argument('--unk-rate', type=float, default=0.1, help='word dropout rate')
    parser.add_argument('--dropout', type=float, default=0.5, help='dropout rate')
    parser.add_argument('--hidden', type=int, default=100, help='LSTM hidden size')
    parser.add_argument('--emb', type=int, default=100, help='word embedding size')
    parser.add_argument('--aligner', default='multi', choices=('multi', 'high', 'none'),
                        help='multi-level aligner, high-level only, or no attention')
    parser.add_argument('--encoder', default='bi', choices=('bi', 'uni', 'none'),
                        help='bidirectional or unidirectional LSTM encoder, or none')
    parser.add_argument('--init', default='zero', choices=('zero', 'encoder'), help='decoder s_0')
    parser.add_argument('--head', default='paper', choices=('paper', 'view'),
                        help='action scores: the paper\'s deep output, or also one shared scorer '
                             'of the forward, left, right and behind views (turn to what is named)')
    parser.add_argument('--words', choices=('embedding', 'chargram'), default='embedding',
                        help='word vectors: a learnt embedding per training word (unseen words are '
                             '<unk>), or that plus the mean of hashed character 3..5-gram vectors '
                             'of <word>, so that a misspelling gets a vector from its characters')
    parser.add_argument('--buckets', type=int, default=8192,
                        help='hash buckets of the character n-grams (--words chargram only)')
    parser.add_argument('--start-headings', choices=('convention', 'all'), default='convention',
                        help='unknown-heading sentences (train and validation) from the corpus '
                             'convention h - 90 only, or from all four start headings')
    parser.add_argument('--mirror', action=argparse.BooleanOptionalAction, default=True,
                        help='also train on the mirror images of the training maps and sentences '
                             '(left <-> right); the shipped default models used --no-mirror')
    parser.add_argument('--paragraph-pairs', action='store_true',
                        help='also train on each two consecutive sentences of the training paragraphs '
                             'joined (route: the first\'s, then the second\'s from where the first '
                             'ends; folds.paragraph_pairs), and their mirror images with --mirror '
                             '(default: off)')
    parser.add_argument('--synthetic', metavar='FILE',
                        help='also train on the synthetic examples of FILE (law-nav augment; '
                             'training maps of this fold only; never validation; default: none)')
    parser.add_argument('--init-from', metavar='DIR',
                        help='go on training the members in DIR (member-NN.pt of the same fold, '
                             'vocabulary and model options) instead of fresh weights; epoch 0 is '
                             'the start (default: fresh weights)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the split, shuffles and init')
    parser.add_argument('--limit', type=int,
                        help='use only the first N train/validation examples (default: all)')
    parser.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress bar (drawn only on a terminal) and no line per epoch')
    return parser

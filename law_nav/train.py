"""``law-nav train``: fit an M-member ensemble as one batched model (NLL, Adam, dropout, early stopping).

Folds and their protocols (vdev, vtest, default) are ``law_nav.folds``.
Each member trains on its own shuffle of the data and keeps its own best epoch by greedy
validation accuracy (the task metric, not log-likelihood). ``--held-out all`` (and ``--seeds``)
trains the members of several folds (and seeds) as one batched model, each on its own fold's data
and writes each fold's folder as a training of that fold alone would. One JSON line per epoch is logged
(train.jsonl); fold.json records the options and each member's chosen epoch.
``--mirror`` (on by default) adds the mirror image of every training sentence: its map reflected
left-right and the words and actions ``left`` and ``right`` swapped (``corpus.mirror``).
The option defaults are the configuration of the shipped vDev models (docs/EXPERIMENTS.md).
"""
import argparse
import json
import time
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from law_nav import corpus, greedy
from law_nav import progress as progress_bar
from law_nav.batch import Data, Table, joined, member_seed
from law_nav.corpus import MAPS
from law_nav.features import NAME_COLUMNS, SEEN_ORDER
from law_nav.folds import PROTOCOLS, VALIDATION_SPLITS
from law_nav.model import LAW, Config, Noise
from law_nav.options import HelpFormatter, numbers
from law_nav.policy import Vocabulary


def loss_per_member(model, table, tokens, lengths, rows, targets, per='step', noise=None, kept=None):
    """Mean NLL of the gold actions, -log P(a*_t | y_t, x_1:N) (eq. 11), one value per member (M,).

    ``per='step'`` averages over all real steps of the batch; ``per='sentence'`` first averages
    within each sentence, so every sentence weighs the same whatever its length. ``noise``: the
    members' dropout masks (``Data.noise``), else the model's own dropout. ``kept`` (M, B, 78):
    which features each sentence sees at every step (``feature_mask``), else all.
    """
    features = table.features[rows] if kept is None else table.features[rows] * kept[:, :, None]
    logits = model(tokens, lengths, features, noise, (targets >= 0).sum(-1))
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


def feature_mask(generators, batch, rate):
    """(M, B, 78): 0 where a sentence loses a whole view feature, member m's from ``generators[m]``.

    Each name of ``features.SEEN_ORDER`` (a wall painting, floor or item) is dropped with
    probability ``rate`` for the whole sentence: its counts in all four directions and, for an item,
    the one-hot of the item at the node; the blocked flags are always seen.
    """
    names = torch.stack([torch.rand(batch, len(SEEN_ORDER), generator=g) >= rate for g in generators])
    return torch.cat([names, names.new_ones(len(generators), batch, 1)], -1)[..., NAME_COLUMNS].float()


def initial_member(config, seed):
    """One member's initial weights, drawn from ``seed`` alone (a state dict with members = 1)."""
    torch.manual_seed(seed)
    return LAW(config, 1).member_state(0)


@dataclass
class Fold:
    """One fold's part of a training: its examples, seed, number of members and where to log.

    ``start`` = (config, words, member states) of trained members to go on from (``--init-from``).
    """

    train: list
    valid: list
    seed: int = 0
    members: int = 10
    start: tuple = None
    log: object = None
    name: str = ''


class Run:
    """A fold while it trains: its vocabulary, data, members' generators, best epochs, log lines."""

    def __init__(self, fold, config, table):
        """Build the fold's vocabulary and data; draw (or take) its members' initial weights."""
        ids = range(fold.members)
        self.fold, self.table, self.epoch = fold, table, 0
        self.gens = [torch.Generator().manual_seed(member_seed(fold.seed, m)) for m in ids]
        self.vocab = Vocabulary.build((e.tokens for e in fold.train), buckets=config.get('buckets', 0))
        self.config = Config(**{**config, 'vocab_size': len(self.vocab)})
        start = fold.start
        if start is not None and (start[0] != self.config or start[1] != self.vocab.words[2:]):
            raise ValueError('--init-from: the members were trained with another config or vocabulary '
                             'than this fold and these options give')
        self.data, self.valid = Data(fold.train, self.vocab, table), Data(fold.valid, self.vocab, table)
        self.states = start[2] if start else [initial_member(self.config, member_seed(fold.seed, m))
                                              for m in ids]
        self.best, self.best_states = [-1.0] * fold.members, list(self.states)
        self.meta = [{} for _ in ids]

    def validate(self, model, epoch):
        """Greedy validation of the fold's members (``model``); keep each member's best epoch so far."""
        acc = accuracy_per_member(model, self.table, self.valid, self.fold.members).tolist()
        for m, a in enumerate(acc):
            if a > self.best[m]:
                self.best[m], self.best_states[m] = a, model.member_state(m)
                self.meta[m] = {'epoch': epoch, 'valid_accuracy': a, 'member': m}
        return acc

    def next_epoch(self, batch):
        """Start the next epoch: every member's own order of the batches (``Data.bucketed``)."""
        self.epoch += 1
        self.batches, self.losses, self.t0 = self.data.bucketed(self.gens, batch), [], time.time()

    def batch(self, config, batch, unk_rate, feature_dropout=0.0):
        """The fold's next (M_k, B) batch, dropout masks and kept features (``feature_mask``, or None).

        All drawn as a lone training of the fold draws them.
        """
        tokens, lengths, rows, targets = self.data.batch(self.batches[len(self.losses)], unk_rate, self.gens)
        noise = self.data.noise(config, self.gens, batch, tokens.shape[2], rows.shape[-1]) \
            if config.dropout else None
        kept = feature_mask(self.gens, rows.shape[1], feature_dropout) if feature_dropout else None
        return tokens, lengths, rows, targets, noise, kept

    def done(self, epochs):
        """Whether the fold has trained all its ``epochs``."""
        return self.epoch == epochs and len(self.losses) == len(self.batches)

    def end_epoch(self, model, progress):
        """Validate the fold's members (``model``), keep each one's best, log the epoch's line."""
        train_time = time.time() - self.t0
        per_member = torch.stack(self.losses).mean(0)
        acc = self.validate(model, self.epoch)
        members = self.fold.members
        record = {'epoch': self.epoch, 'loss': per_member.sum().item() / members,
                  'valid_accuracy': sum(acc) / members, 'valid_accuracy_members': acc,
                  'loss_members': per_member.tolist(), 'train_seconds': train_time,
                  'seconds': time.time() - self.t0}
        if progress:
            progress_bar.write(f'{self.fold.name + " " if self.fold.name else ""}epoch {self.epoch} loss '
                               f'{record["loss"]:.4f} valid {record["valid_accuracy"]:.4f} '
                               f'({record["seconds"]:.1f}s)')
        if self.fold.log is not None:
            self.fold.log.write(json.dumps(record) + '\n')
            self.fold.log.flush()

    def result(self, started):
        """(model of the members' best epochs, vocabulary, per-member meta) of the finished fold."""
        width = len(self.vocab)
        states = [{**s, 'embed': s['embed'][:, :width]} for s in self.best_states]
        meta = self.meta if started is None else \
            [{**m, 'start_valid_accuracy': s['valid_accuracy']} for m, s in zip(self.meta, started)]
        return LAW.stack(self.config, states), self.vocab, meta


def widened(state, width):
    """A member state whose embedding has ``width`` rows: its own rows first, zeros after."""
    embed = state['embed']
    return {**state, 'embed': F.pad(embed, (0, 0, 0, width - embed.shape[1]))}


def adam(params, lr=1e-3, weight_decay=0.0, fused=True):
    """Adam over the members' weights: elementwise, so each member's moments are its own.

    ``fused``: torch's fused kernel, one pass over each weight (the same update, float rounding
    aside); else the per-tensor loop of ``torch.optim.Adam`` (what training used before).
    """
    return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=fused, foreach=False)


class Group:
    """The members of several folds as one batched model and its Adam, stepped together.

    ``stepwise``: teacher-forced logits through the decoder's own step (``LAW.stepped``) instead
    of the training forward (the benchmark's reference).
    """

    def __init__(self, folds, config, lr=1e-3, weight_decay=0.0, fused=True, stepwise=False):
        """Build every fold's run and the batched model of all their members."""
        self.table = Table(tuple(Table.MAPS) + tuple(sorted({e.map for f in folds for e in f.train + f.valid}
                                                          - set(Table.MAPS))))
        self.runs = self.live = [Run(f, config, self.table) for f in folds]
        width = max(len(r.vocab) for r in self.runs)
        self.config = Config(**{**config, 'vocab_size': width})
        self.model = LAW.stack(self.config, [widened(s, width) for r in self.runs for s in r.states]).train()
        torch.manual_seed(folds[0].seed)
        self.opt = adam(self.model.parameters(), lr, weight_decay, fused)
        self.stepwise = stepwise

    def members_of(self, run):
        """Live ``run``'s members of the batched model as a model of their own."""
        first = starts_of(self.live)[self.live.index(run)]
        if first == 0 and run.fold.members == self.model.members:
            return self.model
        return LAW.stack(self.model.config, [self.model.member_state(m)
                                             for m in range(first, first + run.fold.members)])

    def step(self, batch, unk_rate=0.1, loss_per='step', feature_dropout=0.0):
        """One Adam step of every live member on its own fold's next batch (eq. 11)."""
        parts = list(zip(*(r.batch(self.config, batch, unk_rate, feature_dropout) for r in self.live)))
        tokens, lengths, rows = joined(parts[0]), torch.cat(parts[1]), joined(parts[2])
        targets = joined(parts[3], -1)
        noise = Noise(joined([n.words for n in parts[4]]), joined([n.steps for n in parts[4]])) \
            if self.config.dropout else None
        forward = self.model.stepped if self.stepwise else self.model
        kept = joined(parts[5], 1) if feature_dropout else None
        losses = loss_per_member(forward, self.table, tokens, lengths, rows, targets, loss_per, noise, kept)
        self.opt.zero_grad()
        losses.sum().backward()
        self.opt.step()
        for r, loss in zip(self.live, losses.detach().split([r.fold.members for r in self.live])):
            r.losses.append(loss)

    def leave(self, done):
        """The runs ``done`` leave the batch: the model and Adam keep the others' weights and moments."""
        keep = [m for r, at in zip(self.live, starts_of(self.live)) if r not in done
                for m in range(at, at + r.fold.members)]
        self.live = [r for r in self.live if r not in done]
        if not self.live:
            return
        kept = LAW.stack(self.model.config, [self.model.member_state(m) for m in keep]).train()
        opt = adam(kept.parameters(), **{k: self.opt.defaults[k] for k in ('lr', 'weight_decay', 'fused')})
        for p, q in zip(self.model.parameters(), kept.parameters()):
            opt.state[q] = {k: v.clone() if k == 'step' else v[keep].clone()
                            for k, v in self.opt.state[p].items()}
        self.model, self.opt = kept, opt


def train_folds(folds, config, epochs=20, batch=2, lr=1e-3, weight_decay=0.0, unk_rate=0.1,
                progress=True, loss_per='step', feature_dropout=0.0):
    """Train the members of several folds as one batched model; one (model, vocabulary, meta) per fold.

    Every member trains on its own fold's data with its own seed (``member_seed``), shuffles, word
    dropout and dropout masks, drawn as a training of its fold alone draws them, and its Adam
    moments and best epoch (greedy validation accuracy on its own fold) are its own: a member
    trained with others gets the weights it gets alone, up to float rounding. The members' word
    embeddings are one table as wide as the largest vocabulary, member m's own ids in its first
    rows. A fold whose epochs are done leaves the batch. A fold with a ``start`` (``--init-from``)
    has epoch 0 (the start itself) as a candidate too, and its meta keeps ``start_valid_accuracy``.
    ``feature_dropout``: the rate at which a sentence loses each whole view feature (``feature_mask``).
    """
    group = Group(folds, config, lr, weight_decay)
    started = {}
    for r in group.runs:
        if r.fold.start is not None:                           # epoch 0: the members as given
            r.validate(group.members_of(r), 0)
            started[id(r)] = [dict(m) for m in r.meta]
            if progress:
                progress_bar.write(f'epoch 0 valid {sum(r.best) / r.fold.members:.4f}')
        r.next_epoch(batch)
    if epochs == 0:
        group.live = []
    total = epochs * max(len(r.batches) for r in group.runs)
    shown = progress_bar.bar(desc='training', total=total, unit='batch') if progress else None
    while group.live:
        group.step(batch, unk_rate, loss_per, feature_dropout)
        if shown is not None:
            shown.update()
        for r in group.live:
            if len(r.losses) == len(r.batches):               # the fold's epoch is over
                r.end_epoch(group.members_of(r), progress)
                if r.epoch < epochs:
                    r.next_epoch(batch)
        group.leave([r for r in group.live if r.done(epochs)])
    if shown is not None:
        shown.close()
    return [r.result(started.get(id(r))) for r in group.runs]


def starts_of(runs):
    """The first member of each run in the batch."""
    out, at = [], 0
    for r in runs:
        out.append(at)
        at += r.fold.members
    return out


def model_config(args):
    """The model options of ``law-nav train``'s ``args`` (``model.Config`` less the vocabulary)."""
    return {'emb': args.emb, 'hidden': args.hidden, 'dropout': args.dropout,
            'aligner': args.aligner, 'encoder': args.encoder, 'init': args.init,
            'head': args.head, 'words': args.words,
            'buckets': args.buckets if args.words == 'chargram' else 0}


def options(prog='law-nav train'):
    """The command line parser of ``law-nav train`` (``law-nav report`` writes commands with it)."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=HelpFormatter)
    parser.add_argument('--protocol', choices=PROTOCOLS, default='vdev', help='which folds (see above)')
    parser.add_argument('--held-out', choices=MAPS + ('all',),
                        help='test map (vdev, vtest; default: none, required there); all: the three '
                             'folds as one batched model, each written to OUT/<map>')
    parser.add_argument('--lang', choices=tuple(corpus.LANGUAGES), default='en',
                        help='instruction language: en (SingleSentence.xml) or zh (the Mandarin '
                             'translation, one token per character); stored in every member file')
    parser.add_argument('--out', required=True, help='folder for member-NN.pt and train.jsonl')
    parser.add_argument('--members', type=int, default=10, help='ensemble size')
    parser.add_argument('--epochs', type=int, default=20, help='training epochs')
    parser.add_argument('--batch', type=int, default=2, help='examples per member per step')
    parser.add_argument('--lr', type=float, default=1e-3, help='Adam learning rate')
    parser.add_argument('--weight-decay', type=float, default=0.0, help='Adam weight decay')
    parser.add_argument('--loss-per', default='step', choices=('step', 'sentence'),
                        help='average the NLL over all steps of a batch, or per sentence first')
    parser.add_argument('--unk-rate', type=float, default=0.1, help='word dropout rate')
    parser.add_argument('--dropout', type=float, default=0.5, help='dropout rate')
    parser.add_argument('--feature-dropout', type=float, default=0.0,
                        help='rate at which a training sentence loses each whole view feature (a wall '
                             'painting, floor or item: its counts in every direction, for its whole '
                             'route), so that no one landmark is relied on (default: 0, none)')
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
    parser.add_argument('--validation-split', choices=VALIDATION_SPLITS, default='paragraphs',
                        help='which sentences of the training maps validate (vdev, default): 10%% of '
                             'the paragraphs (seeded), or, map-like, those lying wholly in a region '
                             'of each map (a quarter of its cells round a seeded one) that no '
                             'training sentence enters (folds.split_by_region)')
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
    parser.add_argument('--seeds', type=numbers, metavar='S,S...',
                        help='several seeds instead of --seed, trained as one batched model, each '
                             'seed\'s folds in OUT/seed-<S> (default: --seed alone)')
    parser.add_argument('--limit', type=int,
                        help='use only the first N train/validation examples (default: all)')
    parser.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress bar (drawn only on a terminal) and no line per epoch')
    return parser

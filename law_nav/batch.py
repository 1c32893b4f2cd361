"""Training and evaluation data as tensors: the pose table of the corpus maps, padded examples.

``Table`` holds every pose of the training maps (and their mirror images) as a row; ``Data`` holds
examples as padded word ids, pose rows and gold actions, cut into length-bucketed batches with
each member's own dropout masks.
"""
import torch
import torch.nn.functional as F

from law_nav import corpus
from law_nav.corpus import MAPS
from law_nav.model import Noise
from law_nav.pose_table import PoseTable
from law_nav_sim.world import ACTIONS, MIRROR


class Table(PoseTable):
    """Every (map, x, y, heading) of some maps as a row, keyed by map name: the corpus's by default."""

    MAPS = MAPS + tuple(m + MIRROR for m in MAPS)

    def __init__(self, maps=MAPS):
        """Featurize all poses of ``maps`` once (400 rows for the corpus, 800 with its mirrors)."""
        super().__init__({name: corpus.world(name) for name in maps})


class Data:
    """Examples as padded tensors: word ids (D, N), lengths (D,), pose rows and gold actions (D, T)."""

    def __init__(self, examples, vocab, table):
        """Pad every example; gold actions are -1 past the end (and everywhere if the path is illegal)."""
        ids = [vocab.ids(e.tokens) for e in examples]
        T = max(len(e.path) for e in examples)
        self.examples = list(examples)
        self.tokens = vocab.tensor(ids)                  # (D, N), or (D, N, 1 + G) with n-grams
        self.lengths = torch.tensor([len(i) for i in ids])
        self.rows = torch.tensor([[table.index(e.map, p) for p in e.path] + [0] * (T - len(e.path))
                                  for e in examples])
        gold = [[ACTIONS.index(a) for a in e.actions or []] for e in examples]
        self.targets = torch.tensor([g + [-1] * (T - len(g)) for g in gold])
        self.start = self.rows[:, 0]
        self.goal = torch.tensor([table.index(e.map, e.goal) for e in examples])

    def __len__(self):
        """Number of examples."""
        return len(self.examples)

    def bucketed(self, generators, batch):
        """One epoch of (M, B) index batches: every member sees every example once, in its own order.

        Examples are sorted by (actions, words // 4) with per-member random tie-breaks and cut into
        batches, so a step's M x B sentences have similar lengths (little padding); each member
        shuffles its batch order. Member m draws only from ``generators[m]``.
        """
        steps = -(-len(self) // batch)
        key = (self.targets >= 0).sum(1) * 64 + self.lengths // 4
        orders = []
        for g in generators:
            tie = torch.rand(len(self), generator=g)
            order = torch.argsort(key + tie)
            order = torch.cat([order, order[:steps * batch - len(self)]]).view(steps, batch)
            orders.append(order[torch.randperm(steps, generator=g)])
        index = torch.stack(orders)
        return [index[:, s] for s in range(steps)]

    def batch(self, index, unk_rate=0.0, generators=None):
        """Gather examples ``index`` (M, B), trimmed to the longest; word dropout replaces ids by <unk>.

        Member m's word dropout draws from ``generators[m]``, as many numbers whatever the others do.
        With n-gram ids (M, B, N, 1 + G) it replaces only the word id: the n-grams stay.
        """
        lengths = self.lengths[index]
        tokens = self.tokens[index][:, :, :int(lengths.max())]
        if unk_rate:
            u = torch.stack([torch.rand(index.shape[1], self.tokens.shape[1], generator=g)
                             for g in generators])
            words = tokens if tokens.dim() == 3 else tokens[..., 0]
            drop = u[..., :tokens.shape[2]] < unk_rate
            words = torch.where(drop & (words > 0), torch.ones_like(words), words)
            tokens = words if tokens.dim() == 3 else torch.cat([words[..., None], tokens[..., 1:]], -1)
        targets = self.targets[index]
        T = int((targets >= 0).sum(-1).max())
        return tokens, lengths, self.rows[index][..., :T], targets[..., :T]

    def noise(self, config, generators, batch, N, T):
        """The dropout masks of one batch (``model.Noise``), member m's from ``generators[m]``.

        Each member draws masks for the longest sentence and path of the data, cut to N words and T
        steps: what member m draws does not depend on the other members' examples.
        """
        keep = 1.0 - config.dropout
        words, steps = [], []
        for g in generators:
            words.append(torch.rand(batch, self.tokens.shape[1], config.emb, generator=g)[:, :N])
            steps.append(torch.rand(self.targets.shape[1], 2, batch, config.hidden, generator=g)[:T])
        return Noise(*((torch.stack(u) < keep).float() / keep for u in (words, steps)))


def joined(parts, value=0):
    """Tensors of some members (M_k, ...) as one (sum M_k, ...), padded with ``value`` to the longest.

    Every dimension but the first is padded: the batches of several folds' members, side by side.
    """
    size = [max(t.shape[d] for t in parts) for d in range(parts[0].dim())]
    pads = [[p for d in reversed(range(1, t.dim())) for p in (0, size[d] - t.shape[d])] for t in parts]
    return torch.cat([F.pad(t, pad, value=value) for t, pad in zip(parts, pads)])


def member_seed(seed, m):
    """The seed of member m's own random numbers (initial weights, shuffles, dropout)."""
    return seed * 100_003 + m

"""The Listen, Attend, and Walk encoder-aligner-decoder (Mei, Bansal & Walter, AAAI 2016).

Every weight has a leading *member* dimension M, so an ensemble of M independently initialised
models runs (and trains) as one batched pass. Tensors are laid out (M, B, ...): member, batch.
A single model is the case M = 1.
"""
import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

import torch
import torch.nn as nn

from law_nav.features import ITEM_ORDER, NUM_FEATURES, VIEW_FEATURES
from law_nav.recurrent import Reused, Shrinking, lstm_update
from law_nav_sim.world import ACTIONS


@dataclass
class Config:
    """Model hyper-parameters and the paper's ablation switches."""

    vocab_size: int
    emb: int = 100                  # word embedding size (x_j)
    hidden: int = 100               # encoder (per direction) and decoder LSTM size
    features: int = NUM_FEATURES    # world-state size (y_t)
    dropout: float = 0.2
    aligner: str = 'multi'          # multi: [x_j; h_j] (eq. 7) | high: h_j only | none: uniform
    encoder: str = 'bi'             # bi | uni | none (embeddings straight to the aligner)
    init: str = 'zero'              # decoder s_0: zero | encoder (tanh of a map of mean_j h_j)
    head: str = 'paper'             # q_t: paper (eq. 10d) | view (+ each direction's view scored)
    words: str = 'embedding'        # x_j: embedding (E w_j) | chargram (+ mean of its n-grams' rows)
    buckets: int = 0                # hash buckets of the character n-grams (chargram only)

    def __post_init__(self):
        """Reject switches the model does not know."""
        if self.aligner not in ('multi', 'high', 'none'):
            raise ValueError(f'unknown aligner {self.aligner!r}')
        if self.encoder not in ('bi', 'uni', 'none'):
            raise ValueError(f'unknown encoder {self.encoder!r}')
        if self.init not in ('zero', 'encoder'):
            raise ValueError(f'unknown decoder init {self.init!r}')
        if self.head not in ('paper', 'view'):
            raise ValueError(f'unknown action head {self.head!r}')
        if self.words not in ('embedding', 'chargram'):
            raise ValueError(f'unknown word vectors {self.words!r}')
        if (self.words == 'chargram') != (self.buckets != 0):
            raise ValueError(f'words {self.words!r} with {self.buckets!r} n-gram buckets (chargram '
                             'needs buckets > 0, embedding none)')

    @property
    def annotation(self):
        """Size of h_j."""
        return {'bi': 2 * self.hidden, 'uni': self.hidden, 'none': self.emb}[self.encoder]

    @property
    def context(self):
        """Size of z_t: [x_j; h_j] for the multi-level aligner, h_j otherwise."""
        multi = self.aligner != 'high' and self.encoder != 'none'
        return self.emb + self.annotation if multi else self.annotation

    def to_dict(self):
        """Return the config as a plain dict (for checkpoints)."""
        return asdict(self)


class Linear(nn.Module):
    """An affine map with one weight matrix per ensemble member: (M, ..., n_in) -> (M, ..., n_out)."""

    def __init__(self, members, n_in, n_out, bias=True):
        """Initialise uniformly in +-1/sqrt(n_in), as nn.Linear does."""
        super().__init__()
        bound = 1 / math.sqrt(n_in)
        self.weight = nn.Parameter(torch.empty(members, n_in, n_out).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.zeros(members, 1, n_out)) if bias else None

    def forward(self, x):
        """Apply member m's map to x[m]."""
        return affine(x, self.weight, self.bias)


def affine(x, weight, bias=None):
    """Member m's map x[m] W_m (+ b_m) of x (M, ..., n_in) with weights (M, n_in, n_out): (M, ..., n_out)."""
    flat = x.reshape(x.shape[0], -1, x.shape[-1])
    out = torch.bmm(flat, weight) if bias is None else torch.baddbmm(bias, flat, weight)
    return out.reshape(*x.shape[:-1], out.shape[-1])


class LSTMCell(nn.Module):
    """An LSTM step: (i, f, o, g) = (sigma, sigma, sigma, tanh) T [input; h_prev] (eq. 4 and 10a)."""

    def __init__(self, members, n_in, hidden):
        """T is one affine map of the concatenated input and previous hidden state."""
        super().__init__()
        self.T = Linear(members, n_in + hidden, 4 * hidden)
        with torch.no_grad():
            self.T.bias[..., hidden:2 * hidden] = 1.0    # forget gate starts open

    def forward(self, x, state):
        """Return the new (h, c)."""
        h, c = state
        return self.gates(self.T(torch.cat([x, h], -1)), c)

    @staticmethod
    def gates(pre, c):
        """(h, c) from the gates' pre-activations T [input; h_prev] and c_prev."""
        i, f, o, g = pre.chunk(4, -1)
        c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)   # eq. 5 / 10b
        return torch.sigmoid(o) * torch.tanh(c), c                    # eq. 6 / 10c


class Memory(NamedTuple):
    """What the decoder attends over: values [x_j; h_j], their projections U x_j + V h_j, mask.

    ``projected`` (inference only, ``LAW.project``): the values through the weights that read the
    context z_t, so that a step weights N rows of 5 hidden numbers instead of multiplying z_t by them.
    """

    values: torch.Tensor    # (M, B, N, context)
    keys: torch.Tensor      # (M, B, N, hidden), or None without an aligner
    mask: torch.Tensor      # (M, B, N) bool, True at real words
    projected: torch.Tensor = None   # (M, B, N, 5 hidden): [T_z z_j; L_z z_j], or None

    def _map(self, f):
        return Memory(*(None if t is None else f(t) for t in self))

    def select(self, index):
        """Keep batch entries ``index`` (beam search reorders hypotheses this way)."""
        return self._map(lambda t: t[:, index])

    def first(self, k):
        """Keep members 0..k-1 (training's shrinking steps)."""
        return self._map(lambda t: t[:k])

    def repeat(self, batch):
        """View a one-sentence memory as ``batch`` copies of it (no copy is made)."""
        return self._map(lambda t: t.expand(t.shape[0], batch, *t.shape[2:]))

    def slots(self):
        """View a (M, B, ...) memory as (M, B, 1, ...): one for all hypothesis slots of a sentence."""
        return self._map(lambda t: t[:, :, None])


class Noise(NamedTuple):
    """Dropout masks drawn by the trainer, member by member (0, or 1 / (1 - p) where kept)."""

    words: torch.Tensor     # (M, B, N, emb): the word embeddings x_j
    steps: torch.Tensor     # (M, T, 2, B, hidden): E y_t and the deep output, step by step


class Members(nn.Module):
    """A module whose every weight has a leading member dimension: one member out, M stacked in."""

    def __init__(self, config, members=1):
        """Create ``members`` independently initialised copies: embeddings first, then ``_layers``."""
        super().__init__()
        self.config, self.members = config, members
        self.embed = nn.Parameter(torch.randn(members, config.vocab_size, config.emb) * 0.1)
        self._layers(config, members)
        self.drop = nn.Dropout(config.dropout)

    def member_state(self, m):
        """Return member m's weights as a state dict with a member dimension of 1."""
        return {k: v[m:m + 1].detach().clone() for k, v in self.state_dict().items()}

    @classmethod
    def stack(cls, config, states):
        """Build an M-member model from M single-member state dicts."""
        model = cls(config, members=len(states))
        model.load_state_dict({k: torch.cat([s[k].float() for s in states]) for k in states[0]})
        return model


class LAW(Members):
    """Encoder (eq. 4-6), multi-level aligner (eq. 7-9) and decoder with deep output (eq. 10)."""

    def _layers(self, c, M):
        if c.encoder != 'none':
            self.enc_fwd = LSTMCell(M, c.emb, c.hidden)
        if c.encoder == 'bi':
            self.enc_bwd = LSTMCell(M, c.emb, c.hidden)
        if c.aligner != 'none':
            self.W = Linear(M, c.hidden, c.hidden, bias=False)
            self.U = Linear(M, c.emb, c.hidden, bias=False) if c.context != c.annotation or \
                c.encoder == 'none' else None
            self.V = Linear(M, c.annotation, c.hidden) if c.encoder != 'none' else None
            self.v = Linear(M, c.hidden, 1, bias=False)
        self.E = Linear(M, c.features, c.hidden)
        if c.init == 'encoder':
            self.S0 = Linear(M, c.annotation, c.hidden)
        self.dec = LSTMCell(M, c.hidden + c.context, c.hidden)
        self.Ls = Linear(M, c.hidden, c.hidden, bias=False)
        self.Lz = Linear(M, c.context, c.hidden, bias=False)
        self.L0 = Linear(M, c.hidden, len(ACTIONS))
        if c.head == 'view':
            self.G = Linear(M, VIEW_FEATURES, c.hidden)                       # one view's code
            self.K = Linear(M, c.hidden, c.hidden, bias=False)                 # what to look for
            turn = torch.zeros(4, len(ACTIONS))                                # forward, left, right,
            turn[0, 0] = turn[1, 1] = turn[2, 2] = 1.0                         # behind -> actions
            self.A = nn.Parameter(turn.expand(M, 4, len(ACTIONS)).clone())
        if c.words == 'chargram':   # n-gram rows E_g, drawn last: the other weights as without them
            self.grams = nn.Parameter(torch.randn(M, c.buckets, c.emb) * 0.1)

    def dropout(self, x, noise=None):
        """Dropout: the module's own (in training), or ``x * noise`` for a mask the trainer drew."""
        return self.drop(x) if noise is None else x * noise

    def word_vectors(self, tokens):
        """x_j (M, B, N, emb) of word ids (M, B, N), or of [word id, n-gram ids] (M, B, N, 1 + G).

        n-gram id g in 1..buckets is row g - 1 of ``grams``; 0 pads (``policy.Vocabulary.tensor``).
        """
        members = torch.arange(tokens.shape[0])[:, None, None]
        if tokens.dim() == 3:
            return self.embed[members, tokens]                                # x_j = E w_j
        grams, real = (tokens[..., 1:] - 1).clamp(min=0), (tokens[..., 1:] > 0)[..., None]
        rows = (self.grams[members[..., None], grams] * real).sum(-2) / real.sum(-2).clamp(min=1)
        return self.embed[members, tokens[..., 0]] + rows   # x_j = E w_j + mean_{g in G(w_j)} E_g g

    def encode(self, tokens, lengths, noise=None):
        """Encode word ids (M, B, N) with true lengths (M, B) into the aligner's Memory.

        With ``words='chargram'`` the ids are (M, B, N, 1 + G): each word's id and its n-grams'.
        ``noise`` (M, B, N, emb) is a dropout mask for the word embeddings (``Noise.words``).
        """
        M, B, N = tokens.shape[:3]
        mask = torch.arange(N, device=tokens.device) < lengths[..., None]
        x = self.dropout(self.word_vectors(tokens), noise)                   # x_j: (M, B, N, emb)
        if self.config.encoder == 'none':
            h = x
        else:
            h = self._run(self.enc_fwd, x, mask, range(N))                    # forward h_j
            if self.config.encoder == 'bi':                                   # [fwd h_j; bwd h_j]
                h = torch.cat([h, self._run(self.enc_bwd, x, mask, range(N - 1, -1, -1))], -1)
        return self.memory(x, h, mask)

    def memory(self, x, h, mask):
        """The aligner's Memory of word vectors x_j and annotations h_j (M, B, N, ...)."""
        values = h if self.config.context == self.config.annotation else torch.cat([x, h], -1)
        keys = None
        if self.config.aligner != 'none':
            keys = self.V(h) if self.V is not None else 0                    # V h_j
            keys = keys + (self.U(x) if self.U is not None else 0)           # + U x_j
        return Memory(values, keys, mask)

    def _run(self, cell, x, mask, positions):
        """Run an encoder LSTM over ``positions``; padded positions leave the state unchanged."""
        M, B, N, _ = x.shape
        h = c = x.new_zeros(M, B, self.config.hidden)
        out = [None] * N
        for j in positions:
            h2, c2 = cell(x[:, :, j], (h, c))
            keep = mask[:, :, j, None]
            h, c = torch.where(keep, h2, h), torch.where(keep, c2, c)
            out[j] = h * keep
        return torch.stack(out, 2)

    def initial_state(self, memory):
        """The decoder starts from c_0 = 0 and s_0 = 0, or s_0 = tanh(S0 mean_j h_j) (init 'encoder')."""
        M, B = memory.mask.shape[:2]
        zeros = memory.values.new_zeros(M, B, self.config.hidden)
        if self.config.init == 'zero':
            return zeros, zeros
        h = memory.values[..., -self.config.annotation:]                      # h_j is the tail of z
        mean = (h * memory.mask[..., None]).sum(2) / memory.mask.sum(2, keepdim=True)
        return torch.tanh(self.S0(mean)), zeros

    def attend(self, memory, s_prev):
        """Return the context z_t and the weights alpha_tj (eq. 7-9).

        ``s_prev`` may have more batch dimensions than ``memory`` has (M, B, ...): a memory of
        shape (M, B, 1, N) serves (M, B, K) hypotheses of B sentences without copies.
        """
        alpha = self.attention(memory, s_prev)
        return (alpha[..., None] * memory.values).sum(-2), alpha             # eq. 7

    def attention(self, memory, s_prev):
        """The weights alpha_tj of ``attend`` (eq. 8-9)."""
        return self.weights(memory, s_prev, None if memory.keys is None else self.W(s_prev))

    def weights(self, memory, s_prev, Ws, v=None):
        """alpha_tj from W s_{t-1} (``Ws``; None without an aligner: uniform over the words).

        ``v``: the weights of v (default: the module's; training's shrinking steps pass a prefix
        of its members, sorted).
        """
        if Ws is None:                                                        # no aligner
            beta = memory.values.new_zeros(s_prev.shape[:-1] + memory.mask.shape[-1:])
        else:                                                                 # eq. 9
            e = torch.tanh(Ws[..., None, :] + memory.keys)
            beta = affine(e, self.v.weight if v is None else v)[..., 0]
        return torch.softmax(beta.masked_fill(~memory.mask, -1e9), -1)       # eq. 8

    def step(self, memory, state, features, noise=None):
        """One decoder step on world state y_t (M, B, 78): return action logits q_t and the state.

        ``noise`` (M, 2, B, hidden) holds dropout masks for E y_t and the deep output (``Noise.steps``).
        """
        q, state, _ = self.step_attending(memory, state, features, noise)
        return q, state

    def project(self, memory):
        """``memory`` with its values projected through the weights that read z_t (inference).

        The decoder reads z_t only through T_z z_t (its LSTM's gates) and L_z z_t (eq. 10d), and
        z_t = sum_j alpha_tj z_j; so each step can weight the rows [T_z z_j; L_z z_j], computed
        once per sentence, instead of multiplying z_t by T_z and L_z: fewer weights read per step.
        The same sums, added in another order (results agree to float rounding).
        """
        H, C = self.config.hidden, self.config.context
        weight = torch.cat([self.dec.T.weight[:, H:H + C], self.Lz.weight], -1)   # (M, C, 5H)
        values = memory.values
        projected = torch.bmm(values.reshape(values.shape[0], -1, C), weight)
        return memory._replace(projected=projected.view(*values.shape[:-1], 5 * H))

    def step_attending(self, memory, state, features, noise=None):
        """``step``, also returning the step's attention weights alpha_tj over the words (M, B, N)."""
        Ey = self.dropout(self.E(features), None if noise is None else noise[:, 0])
        if memory.projected is not None:                                     # project()ed memory
            H = self.config.hidden
            alpha = self.attention(memory, state[0])
            read = (alpha[..., None] * memory.projected).sum(-2)             # [T_z z_t; L_z z_t]
            T, C, M = self.dec.T, self.config.context, Ey.shape[0]         # T's rows: [E y; z; s]
            gates = torch.baddbmm(torch.baddbmm(T.bias, Ey.reshape(M, -1, H), T.weight[:, :H]),
                                  state[0].reshape(M, -1, H), T.weight[:, H + C:])
            s, c = self.dec.gates(gates.view(read.shape[:-1] + (4 * H,)) + read[..., :4 * H],
                                  state[1])                                  # eq. 10a-c
            out = self.dropout(Ey + self.Ls(s) + read[..., 4 * H:], None if noise is None else noise[:, 1])
        else:
            z, alpha = self.attend(memory, state[0])
            s, c = self.dec(torch.cat([Ey, z], -1), state)                   # eq. 10a-c
            out = self.dropout(Ey + self.Ls(s) + self.Lz(z), None if noise is None else noise[:, 1])
        return self.scores(out, features), (s, c), alpha

    def scores(self, out, features):
        """The action scores q_t of the deep output ``out`` (eq. 10d), with head 'view' the views' too."""
        q = self.L0(out)                                                     # eq. 10d
        if self.config.head == 'view':                                       # one scorer, 4 views:
            views = features[..., len(ITEM_ORDER):].unflatten(-1, (4, VIEW_FEATURES))
            r = (torch.tanh(self.G(views)) * self.K(out)[..., None, :]).sum(-1)   # r_d = K out . g(y_d)
            q = q + torch.einsum('m...d,mda->m...a', r, self.A)                # + sum_d r_d A_d
        return q

    def forward(self, tokens, lengths, features, noise=None, steps=None):
        """Teacher-forced logits (M, B, T, 4) for world states (M, B, T, 78) along gold paths (training).

        The equations of ``encode`` and ``step``, arranged for training: what does not feed the
        recurrence runs once over all positions (E y_t, the input columns of the LSTMs' T, the
        deep output and q_t), and a decoder step is one product of s_{t-1} with [T_s, W] and one
        of alpha_t with [z_j; T_z z_j] (the sums of ``step`` added in another order). The gradient
        of each recurrent weight, and of those values, is one product over all steps
        (``law_nav.recurrent``).
        ``steps`` (M, B): each path's number of gold actions (default: T); a member whose paths have
        all ended stops stepping (``Shrinking``), its logits past them are those of a zero state.
        ``noise``: the dropout masks of every member (``Noise``), else the module's own dropout.
        """
        c, (M, B, T, _) = self.config, features.shape
        H, C = c.hidden, c.context
        x = self.dropout(self.word_vectors(tokens), None if noise is None else noise.words)   # x_j
        N = x.shape[2]
        mask = torch.arange(N) < lengths[..., None]
        memory = self.memory(x, x if c.encoder == 'none' else self.sweep(x, lengths, mask), mask)
        drop = (None, None) if noise is None else noise.steps.permute(2, 0, 3, 1, 4)   # (2, M, B, T, H)
        Ey = self.dropout(self.E(features), drop[0])                        # E y_t for every t
        Ty, Tz, Ts = self.dec.T.weight.split([H, C, H], 1)                  # T's rows: [E y; z; s]
        gates_y = torch.baddbmm(self.dec.T.bias, Ey.reshape(M, -1, H), Ty).view(M, B, T, 4 * H)
        values = memory.values
        read = torch.cat([values, torch.bmm(values.reshape(M, -1, C), Tz).view(M, B, N, 4 * H)], -1)
        rows = Shrinking(torch.full((M,), T) if steps is None else steps.max(1).values, T)
        s, cell = map(rows.sort, self.initial_state(memory))                # members by their last step
        read, memory = rows.sort(read), memory._map(rows.sort)
        recurrent = Reused(rows.sort(Ts if memory.keys is None else torch.cat([Ts, self.W.weight], -1)))
        attended = Reused(read.view(M * B, N, -1))                          # rows: (member, sentence)
        v = None if memory.keys is None else rows.sort(self.v.weight)
        states, contexts = [], []
        for k, gates_t in zip(rows.active, rows.sort(gates_y).movedim(2, 0).unbind()):
            s, cell, live = s[:k], cell[:k], memory.first(k)
            sW = recurrent(s)                                               # [T_s s_{t-1}; W s_{t-1}]
            alpha = self.weights(live, s, None if v is None else sW[..., 4 * H:],
                                 None if v is None else v[:k])                       # eq. 8-9
            z = attended(alpha.view(k * B, 1, N)).view(k, B, -1)           # eq. 7: [z_t; T_z z_t]
            s, cell = lstm_update(gates_t[:k] + sW[..., :4 * H] + z[..., C:], cell)          # eq. 10a-c
            states.append(s)
            contexts.append(z[..., :C])
        s, z = rows.stacked(states, 2), rows.stacked(contexts, 2)
        out = self.dropout(Ey + self.Ls(s) + self.Lz(z), drop[1])           # eq. 10d
        return self.scores(out, features)

    def stepped(self, tokens, lengths, features, noise=None, steps=None):
        """``forward`` through the decoder's own ``encode`` and ``step``, one world state at a time.

        What training computed before ``forward`` was arranged for it: the reference that the
        tests and ``law-nav bench`` compare ``forward`` with. Every member steps all T states
        (``steps`` is taken for ``forward``'s signature: the logits within them are the same).
        """
        memory = self.encode(tokens, lengths, None if noise is None else noise.words)
        state, logits = self.initial_state(memory), []
        for t in range(features.shape[2]):
            q, state = self.step(memory, state, features[:, :, t],
                                 None if noise is None else noise.steps[:, t])
            logits.append(q)
        return torch.stack(logits, 2)

    def sweep(self, x, lengths, mask):
        """The encoder LSTMs over word vectors x (M, B, N, emb) at once (training): h_j (eq. 4-6).

        The input columns of T run once over all words; the backward LSTM reads each sentence
        reversed within its own length, so that both directions meet their padding last, and both
        directions step as one product. Padded positions come out zero.
        """
        M, B, N, E = x.shape
        cells = [self.enc_fwd] + ([self.enc_bwd] if self.config.encoder == 'bi' else [])
        j = torch.arange(N)
        back = torch.where(mask, lengths[..., None] - 1 - j, j)[..., None]  # each sentence reversed
        inputs = [x, x.gather(2, back.expand(-1, -1, -1, E))][:len(cells)]
        Tx, Th = zip(*(cell.T.weight.split([E, self.config.hidden], 1) for cell in cells))
        pre = torch.cat([torch.baddbmm(cell.T.bias, v.reshape(M, -1, E), w)
                         for cell, v, w in zip(cells, inputs, Tx)]).view(len(cells) * M, B, N, -1)
        rows = Shrinking(lengths.max(1).values.repeat(len(cells)), N)       # (D M,): a sentence's words
        recurrent = Reused(rows.sort(torch.cat(Th)))                        # (D M, H, 4H)
        h = c = x.new_zeros(len(cells) * M, B, self.config.hidden)
        out = []
        for k, pre_t in zip(rows.active, rows.sort(pre).movedim(2, 0).unbind()):
            h, c = lstm_update(pre_t[:k] + recurrent(h[:k]), c[:k])
            out.append(h)
        h = rows.stacked(out, 2)
        if len(cells) == 2:                                                 # [fwd h_j; bwd h_j]
            h = torch.cat([h[:M], h[M:].gather(2, back.expand(-1, -1, -1, h.shape[-1]))], -1)
        return h * mask[..., None]

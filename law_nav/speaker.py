"""A speaker P(words | route): the route's steps encoded by an LSTM, words decoded with attention.

For pragmatic reranking (Fried, Andreas & Klein, NAACL 2018): the follower's beam proposes routes,
the speaker says how well each route explains the instruction (``law_nav.rerank``). A route step t
is the world state y_t at the t-th pose (``law_nav.features``, 78 numbers) and the action a_t taken
there (one-hot over ``model.ACTIONS``, the last one ``stop``). As ``law_nav.model``, every weight
has a leading member dimension M; tensors are (M, B, ...). Trained by ``law_nav.train_speaker`` on
the follower's folds (``folds.fold_sets``). Files ``speaker-NN.pt`` are read with ``weights_only=True``
(``law_nav.weights``).
"""
from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F

from law_nav import weights
from law_nav.features import NUM_FEATURES
from law_nav.model import Linear, LSTMCell, Members
from law_nav.model_files import ModelError, model_folder
from law_nav.policy import PAD, UNK, Vocabulary
from law_nav_sim.world import ACTIONS, MIRROR

END = '</s>'                  # the end-of-sentence word, id 2 of a speaker vocabulary
FORMAT = 'law_nav/speaker-1'
FILES = 'speaker-*.pt'


@dataclass
class SpeakerConfig:
    """Speaker sizes."""

    vocab_size: int
    emb: int = 64                   # word embedding size
    hidden: int = 100               # route encoder and word decoder LSTM size
    features: int = NUM_FEATURES    # world-state size (y_t)
    dropout: float = 0.3

    def to_dict(self):
        """The config as a plain dict (for files)."""
        return asdict(self)


def vocabulary(examples, min_count=2):
    """Words seen ``min_count`` times in the (unmirrored) training sentences, after ``END``.

    Rarer words become ``<unk>``, so the speaker learns to predict ``<unk>`` (unseen test words).
    """
    built = Vocabulary.build((e.tokens for e in examples if not e.map.endswith(MIRROR)), min_count)
    return Vocabulary([END] + built.words[2:])


class Speaker(Members):
    """Route encoder (LSTM over [y_t; a_t]) and word decoder (LSTM, attention over the steps)."""

    def _layers(self, c, M):
        self.enc = LSTMCell(M, c.features + len(ACTIONS), c.hidden)
        self.dec = LSTMCell(M, c.emb, c.hidden)
        self.W = Linear(M, c.hidden, c.hidden, bias=False)
        self.Ls = Linear(M, c.hidden, c.hidden, bias=False)
        self.Lz = Linear(M, c.hidden, c.hidden)
        self.L0 = Linear(M, c.hidden, c.vocab_size)

    def encode(self, features, actions, steps):
        """Route annotations h_t (M, B, T, hidden), their mask, and the last real step's (h, c)."""
        M, B, T, _ = features.shape
        real = torch.arange(T) < steps[..., None]                                   # (M, B, T)
        u = torch.cat([features, F.one_hot(actions.clamp(min=0), len(ACTIONS)) * real[..., None]], -1)
        h = c = features.new_zeros(M, B, self.config.hidden)
        hs, cs = [], []
        for t in range(T):
            h, c = self.enc(self.drop(u[:, :, t]), (h, c))              # h_t = LSTM([y_t; a_t], h_t-1)
            hs.append(h)
            cs.append(c)
        last = (steps - 1).clamp(min=0)[:, :, None, None].expand(M, B, 1, self.config.hidden)
        hs, cs = torch.stack(hs, 2), torch.stack(cs, 2)
        return hs, real, (hs.gather(2, last)[:, :, 0], cs.gather(2, last)[:, :, 0])

    def forward(self, features, actions, steps, words):
        """Next-word log-probabilities (M, B, N, V) after each prefix of ``words`` (M, B, N).

        ``words[..., 0]`` is the start symbol (id 0); padding past the end is ignored by callers.
        """
        h, real, state = self.encode(features, actions, steps)
        x = self.drop(self.embed[torch.arange(self.members)[:, None, None], words])   # w_i-1: (M, B, N, emb)
        s = []
        for i in range(words.shape[2]):
            state = self.dec(x[:, :, i], state)                         # s_i = LSTM(w_i-1, s_i-1)
            s.append(state[0])
        return self.words_out(torch.stack(s, 2), h, real)             # s: (M, B, N, hidden)

    def words_out(self, s, h, real):
        """Next-word log-probabilities (M, B, N, V) from decoder states ``s`` and route annotations ``h``."""
        beta = torch.einsum('mbnh,mbth->mbnt', self.W(s), h)            # beta_it = (W s_i) . h_t
        alpha = torch.softmax(beta.masked_fill(~real[:, :, None], -1e9), -1)   # alpha_it over steps t
        z = torch.einsum('mbnt,mbth->mbnh', alpha, h)                   # z_i = sum_t alpha_it h_t
        logits = self.L0(self.drop(torch.tanh(self.Ls(s) + self.Lz(z))))   # q_i = L0 tanh(Ls s_i + Lz z_i)
        return torch.log_softmax(logits.masked_fill(torch.arange(logits.shape[-1]) == 0, -1e9), -1)


def teacher_forced(tokens, lengths):
    """Decoder inputs (start symbol, then the words) and targets (the words, then ``END``; -1 after)."""
    N = tokens.shape[-1]
    pos = torch.arange(N + 1)
    padded = torch.cat([tokens, torch.zeros_like(tokens[..., :1])], -1)
    targets = torch.where(pos < lengths[..., None], padded, -1)
    targets = torch.where(pos == lengths[..., None], 2, targets)                    # END is id 2
    return torch.cat([torch.zeros_like(tokens[..., :1]), tokens], -1), targets


def word_logp(model, features, actions, tokens, lengths):
    """Per-member log P(words, END | route) of each sentence (M, B): the sum over its words."""
    words, targets = teacher_forced(tokens, lengths)
    logp = model(features, actions, (actions >= 0).sum(-1), words)
    return logp.gather(-1, targets.clamp(min=0)[..., None])[..., 0].mul(targets >= 0).sum(-1)


def save(path, model, m, vocab, meta=None):
    """Write member ``m`` of ``model`` to ``path`` (weight matrices in int8, as follower files)."""
    weights.save_file(path, FORMAT, model, m, vocab, meta)


def load_file(path):
    """Read one speaker file (untrusted, ``weights_only=True``); return (config, words, state, meta)."""
    blob = weights.read_blob(path, FORMAT)
    try:
        if not all(isinstance(blob.get(k), dict) for k in ('config', 'meta')):
            raise ModelError('malformed speaker file: config and meta must be dicts')
        try:
            config = SpeakerConfig(**blob['config'])
        except TypeError as e:
            raise ModelError(f'malformed config ({e})') from None
        weights.check_sizes(config, ('vocab_size', 'emb', 'hidden', 'features'),
                               config.vocab_size * (config.emb + config.hidden) + 8 * config.hidden ** 2)
        if config.features != NUM_FEATURES:
            raise ModelError(f'the speaker reads {config.features} world features; '
                                        f'law_nav has {NUM_FEATURES}')
        words = weights.check_vocab(blob.get('vocab'), config.vocab_size, (PAD, UNK))
        expected = {k: v.shape for k, v in Speaker(config, 1).state_dict().items()}
        return config, words, weights.check_weights(blob.get('state'), expected), blob['meta']
    except ModelError as e:
        raise ModelError(f'{path}: {e}') from None


def load(folder):
    """Every ``speaker-*.pt`` in ``folder`` as one M-member Speaker: (speaker, vocabulary, meta)."""
    files = sorted(model_folder(folder).glob(FILES))
    if not files:
        raise ModelError(f'no {FILES} speaker files in {folder}')
    members = [load_file(f) for f in files]
    config, words = members[0][:2]
    if any(m[0] != config or m[1] != words for m in members):
        raise ModelError(f'{folder}: speaker members differ in config or vocabulary')
    return Speaker.stack(config, [m[2] for m in members]).eval(), Vocabulary(words), members[0][3]


@torch.inference_mode()
def route_logp(model, vocab, features, routes, sentences, batch=256):
    """The ensemble's log P(words | route) of each (route, sentence) pair (a list of floats).

    ``routes``: (feature rows, action names ending in ``stop``) with rows into ``features`` (R, 78);
    the members' next-word distributions are averaged (log of their mean), so each is a proper
    distribution over the vocabulary.
    """
    out = []
    for start in range(0, len(routes), batch):
        part = range(start, min(start + batch, len(routes)))
        rows, acts = route_tensors([routes[i] for i in part])
        ids = [vocab.ids(sentences[i]) for i in part]
        N = max(map(len, ids))
        tokens = torch.tensor([i + [0] * (N - len(i)) for i in ids])
        lengths = torch.tensor([len(i) for i in ids])
        out += ensemble_logp(model, features[rows], acts, tokens, lengths).tolist()
    return out


def route_tensors(routes):
    """Feature rows (B, T) and action ids (B, T; -1 past the end) of (rows, action names) routes."""
    T = max(len(r[0]) for r in routes)
    rows = torch.tensor([r[0] + [0] * (T - len(r[0])) for r in routes])
    acts = torch.tensor([[ACTIONS.index(a) for a in r[1]] + [-1] * (T - len(r[1])) for r in routes])
    return rows, acts


def ensemble_mean(logp):
    """The ensemble's next-word log-probabilities: log of the members' mean probability (dim 0)."""
    return torch.logsumexp(logp, 0) - torch.log(torch.tensor(float(logp.shape[0])))


MAX_WORDS = 40   # longest generated sentence (the longest corpus single sentence has 46 words; 99% <= 24)
UNK_ID = 1


@torch.inference_mode()
def generate(model, vocab, features, routes, sample=False, generator=None, max_words=MAX_WORDS,
             batch=256):
    """Describe each route: a list of (tokens, ensemble log P(tokens, END | route)).

    ``routes`` as ``route_logp``. Word by word from the members' averaged next-word distribution
    (``ensemble_mean``, the rule ``route_logp`` scores with), never ``<pad>`` or ``<unk>``, and at
    least one word before ``END`` (an empty sentence reads as ``<unk>``): the most
    probable word (greedy), or a draw from that distribution renormalised without ``<unk>``
    (``sample``, from ``generator``). A sentence ends at ``END``, or is cut at ``max_words`` words
    (its score then ends with the log-probability of ``END`` there). The score is that of the whole
    distribution, so it equals ``route_logp`` of the sentence.
    """
    model.eval()
    out, M = [], model.members
    for start in range(0, len(routes), batch):
        rows, acts = route_tensors(routes[start:start + batch])
        B = len(rows)
        h, real, state = model.encode(features[rows].expand(M, -1, -1, -1), acts.expand(M, -1, -1),
                                      (acts >= 0).sum(-1).expand(M, -1))
        word = torch.zeros(M, B, dtype=torch.long)
        done, score = torch.zeros(B, dtype=torch.bool), torch.zeros(B)
        words = [[] for _ in range(B)]
        for i in range(max_words + 1):
            state = model.dec(model.embed[torch.arange(M)[:, None], word], state)
            logp = ensemble_mean(model.words_out(state[0][:, :, None], h, real)[:, :, 0])   # (B, V)
            allowed = logp.clone()
            allowed[:, [0, UNK_ID] + ([2] if i == 0 else [])] = -float('inf')   # a word before END
            if i == max_words:
                choice = torch.full((B,), 2)                          # END is id 2
            elif sample:
                choice = torch.multinomial(torch.softmax(allowed, -1), 1, generator=generator)[:, 0]
            else:
                choice = allowed.argmax(-1)
            score += logp.gather(1, choice[:, None])[:, 0] * ~done
            for b in torch.nonzero(~done & (choice != 2))[:, 0].tolist():
                words[b].append(vocab.words[choice[b]])
            done |= choice == 2
            if done.all():
                break
            word = choice.expand(M, -1)
        out += list(zip(words, score.tolist()))
    return out


def ensemble_logp(model, features, actions, tokens, lengths):
    """The log P(words, END | route) (B,) under the members' averaged next-word distributions."""
    M = model.members
    words, targets = teacher_forced(tokens, lengths)
    steps = (actions >= 0).sum(-1)
    logp = model(features.expand(M, -1, -1, -1), actions.expand(M, -1, -1), steps.expand(M, -1),
                 words.expand(M, -1, -1))
    mean = ensemble_mean(logp)                                                    # log mean_m P_m(w | ...)
    return mean.gather(-1, targets.clamp(min=0)[..., None])[..., 0].mul(targets >= 0).sum(-1)

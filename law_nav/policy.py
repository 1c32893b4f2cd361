"""A trained ensemble as a step-by-step policy: the one interface evaluation and the planner share."""
import time
from dataclasses import dataclass

import torch

from law_nav.features import NUM_FEATURES, featurize_tensor
from law_nav_sim.world import ACTIONS

MAX_STEPS = 50   # per sentence; ends runaway hypotheses
WORDS = 1024     # word slots (sentences x their longest) decoded together by ``decode``
UNK, PAD = '<unk>', '<pad>'
GRAMS = (3, 4, 5)   # the character n-gram lengths of ``<word>`` (``--words chargram``)


def fnv1a(data):
    """The 32-bit FNV-1a hash of ``data`` (bytes): fastText's n-gram hash, the same in every process."""
    h = 2166136261
    for byte in data:
        h = ((h ^ byte) * 16777619) & 0xFFFFFFFF
    return h


def char_ngrams(word, buckets):
    """Bucket ids 1..buckets of the character n-grams of ``<word>``, n in GRAMS (fastText-style).

    An n-gram's id is 1 + ``fnv1a`` of its UTF-8 bytes modulo ``buckets`` (Python's ``hash`` of a
    string differs from process to process); 0 is left for padding.
    """
    text = f'<{word}>'
    return [1 + fnv1a(text[i:i + n].encode()) % buckets for n in GRAMS for i in range(len(text) - n + 1)]


class Vocabulary:
    """Word ids from the training maps only; unseen words map to ``<unk>``.

    With ``buckets`` > 0 (``--words chargram``) each token is [word id, its n-gram ids ...]
    (``char_ngrams``): an unseen word still reaches the model as its character n-grams.
    """

    def __init__(self, words, buckets=0):
        """``words`` are the known words in id order; ids 0 and 1 are <pad> and <unk>."""
        self.words = [PAD, UNK] + [w for w in words if w not in (PAD, UNK)]
        self.index = {w: i for i, w in enumerate(self.words)}
        self.buckets, self._grams = buckets, {}

    @classmethod
    def build(cls, sentences, min_count=1, buckets=0):
        """Collect every word seen at least ``min_count`` times, in first-seen order."""
        counts = {}
        for tokens in sentences:
            for t in tokens:
                counts[t] = counts.get(t, 0) + 1
        return cls([w for w, n in counts.items() if n >= min_count], buckets)

    def ids(self, tokens):
        """Map tokens to ids; an empty sentence becomes a single <unk>.

        With n-gram buckets, each token's id is the list [word id, n-gram ids ...] (``char_ngrams``).
        """
        ids = [self.index.get(t, 1) for t in tokens] or [1]
        if not self.buckets:
            return ids
        return [[i, *self.grams(t)] for i, t in zip(ids, tokens)] if tokens else [[1]]

    def grams(self, word):
        """The n-gram ids of ``word`` (remembered)."""
        if word not in self._grams:
            self._grams[word] = char_ngrams(word, self.buckets)
        return self._grams[word]

    def tensor(self, ids):
        """Pad the ``ids`` of sentences with 0: (B, N) word ids, or (B, N, 1 + G) with n-gram ids."""
        N = max(map(len, ids))
        if not self.buckets:
            return torch.tensor([i + [0] * (N - len(i)) for i in ids])
        G = max(len(w) for i in ids for w in i)
        return torch.tensor([[w + [0] * (G - len(w)) for w in i] + [[0] * G] * (N - len(i)) for i in ids])

    def __len__(self):
        """Number of ids, padding and unknown included."""
        return len(self.words)


@dataclass
class Sentence:
    """An encoded sentence: the ensemble's attention memory for one instruction."""

    tokens: list
    memory: object


class Policy:
    """Average of the members' per-step action distributions (the paper's ensemble rule)."""

    def __init__(self, model, vocab, lang='en', meta=None):
        """Wrap an M-member ``law_nav.model.LAW`` and its vocabulary; switches to eval mode.

        ``lang`` is the instruction language it was trained on ('en' or 'zh', ``corpus.LANGUAGES``);
        ``meta`` is what the model files say about its training (protocol, held-out map, ...).
        """
        if vocab.buckets != getattr(model.config, 'buckets', 0):
            raise ValueError(f'the vocabulary has {vocab.buckets} n-gram buckets, the model '
                             f'{model.config.buckets}')
        self.model, self.vocab, self.lang = model.eval(), vocab, lang
        self.meta = dict(meta or {})
        self.step_seconds = None   # a list: every ``step`` appends how long it took (benchmarks)

    @torch.inference_mode()
    def memory(self, tokens, lengths):
        """Encode word ids (B, N) of true lengths (B,) for all members: the Memory (M, B, N).

        With n-gram ids the ids are (B, N, 1 + G) (``Vocabulary.tensor``).
        """
        M, B = self.model.members, len(tokens)
        return self.model.project(self.model.encode(tokens.expand(M, *tokens.shape), lengths.expand(M, B)))

    def encode(self, tokens):
        """Encode one tokenised sentence for all members at once."""
        ids = self.vocab.tensor([self.vocab.ids(tokens)])
        return Sentence(list(tokens), self.memory(ids, torch.tensor([ids.shape[1]])))

    def start(self, sentence, batch=1):
        """Return the decoder state at the first step of ``sentence`` (``batch`` hypotheses)."""
        return self.model.initial_state(sentence.memory.repeat(batch))

    @torch.inference_mode()
    def step(self, sentence, state, observations):
        """Given one observation per hypothesis, return (probabilities (B, 4), new state)."""
        t0 = time.perf_counter()
        y = featurize_tensor(observations).expand(self.model.members, -1, -1)
        memory = sentence.memory.repeat(len(observations))
        logits, state = self.model.step(memory, state, y)
        probs = ensemble_probs(logits)[0]
        if self.step_seconds is not None:
            self.step_seconds.append(time.perf_counter() - t0)
        return probs, state


    @torch.inference_mode()
    def trace(self, tokens, observations):
        """Decode ``tokens`` along ``observations`` (one per decision, in order), keeping the attention.

        Return (probabilities (T, 4), attention (T, N)): at each of the T steps the ensemble's action
        distribution and the members' mean attention weights over the N words of the sentence (every
        row non-negative, summing to 1). The decoder starts at the first observation, as decoding
        does. ``step`` stays as fast as it is: only this method collects the weights.
        """
        sentence = self.encode(tokens)
        state, M = self.start(sentence), self.model.members
        probs, weights = [], []
        for y in featurize_tensor(observations).view(-1, 1, 1, NUM_FEATURES):
            logits, state, alpha = self.model.step_attending(sentence.memory, state, y.expand(M, 1, -1))
            probs.append(torch.softmax(logits, -1).mean(0)[0])
            weights.append(alpha.double().mean(0)[0].float())   # exact mean of equal rows
        if not probs:
            return torch.zeros(0, len(ACTIONS)), torch.zeros(0, sentence.memory.mask.shape[-1])
        return torch.stack(probs), torch.stack(weights)


def ensemble_probs(logits):
    """The ensemble's action distribution (1, B, 4) from the members' logits (M, B, 4)."""
    return torch.softmax(logits, -1).mean(0, keepdim=True)


def member_probs(logits):
    """Each member's own action distribution (M, B, 4)."""
    return torch.softmax(logits, -1)


FORWARD = ACTIONS.index('forward')


def into_wall(action, blocked):
    """The rule every decoder keeps: action id ``action`` is ``forward`` where forward is blocked."""
    return action == FORWARD and bool(blocked)


def without_walls(probs, blocked):
    """``probs`` (..., 4) with ``forward`` set to -1 where ``blocked`` (...): ``into_wall`` for tensors."""
    return probs.masked_fill(blocked[..., None] & (torch.arange(len(ACTIONS)) == FORWARD), -1.0)


def best_action(probs, blocked):
    """The most probable action, never ``forward`` into a wall."""
    return ACTIONS[int(without_walls(probs, torch.tensor(bool(blocked))).argmax())]


def padded(vocab, sentences):
    """Word ids (B, N) (``Vocabulary.tensor``), padded with 0, and lengths (B,) of tokenised ``sentences``."""
    ids = [vocab.ids(tokens) for tokens in sentences]
    return vocab.tensor(ids), torch.tensor([len(i) for i in ids])


def by_length(vocab, examples, words):
    """Yield (k, indices of examples) for sentence k = 0, 1, ...: similar lengths together.

    Each group has at most ``words`` word slots (sentences x the longest one): little is padding.
    """
    for k in range(max(len(sentences) for *_, sentences in examples)):
        todo = [i for i, (*_, sentences) in enumerate(examples) if len(sentences) > k]
        todo.sort(key=lambda i: len(vocab.ids(examples[i][2][k])))
        group = []
        for i in todo:
            if group and (len(group) + 1) * len(vocab.ids(examples[i][2][k])) > words:
                yield k, group
                group = []
            group.append(i)
        yield k, group

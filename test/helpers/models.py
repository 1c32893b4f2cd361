"""Model folders for the planner tests: a scripted walker, a tiny trained model, a shipped one."""
import random
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

import torch
from conftest import REPO

from helpers.processes import LAW_NAV
from law_nav.checkpoint import save_member
from law_nav.features import BLOCKED
from law_nav.model import LAW, Config
from law_nav.policy import Vocabulary
from law_nav_sim.world import ACTIONS

WORDS = ['go', 'forward', 'turn', 'left', 'right', 'walk', 'to', 'the', 'lamp', 'sofa']
HELD_OUT = 'l'     # the map the closed-loop tests decode: no model used on it was trained on it


def zeroed(config, members):
    """A LAW model of ``members`` members with every weight zero (the hand-set ones come after)."""
    model = LAW(config, members)
    with torch.no_grad():
        for p in model.parameters():
            p.zero_()
    return model


def save_members(folder, model, vocab):
    """Write every member of ``model`` into ``folder`` (fp16, no int8 rounding); return the folder."""
    folder.mkdir(parents=True, exist_ok=True)
    for m in range(model.members):
        save_member(folder / f'member-{m:02d}.pt', model, m, vocab, int8=False)
    return folder


def made_once(save, name):
    """A function returning the model folder ``save`` writes, made once per test process."""
    @lru_cache(maxsize=None)
    def made():
        return save(Path(tempfile.mkdtemp(prefix=f'law_nav_{name}_')))
    made.__doc__ = f'A {name} model folder, made once per test process.'
    return made


def preferring(second, members):
    """A zeroed model whose output bias prefers forward (20), then ``second`` (10)."""
    model = zeroed(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=8), members)
    with torch.no_grad():
        model.L0.bias[..., ACTIONS.index('forward')] = 20.0
        model.L0.bias[..., ACTIONS.index(second)] = 10.0
    return model


def save_walker(folder, members=2):
    """A real LAW checkpoint whose weights walk forward until blocked, then stop.

    All weights are zero except the output bias (forward 20, stop 10) and one feature path that
    adds 30 to stop when forward is blocked: greedy and beam search both walk to the wall.
    """
    model = preferring('stop', members)
    with torch.no_grad():
        model.E.weight[:, BLOCKED, 0] = 30.0
        model.L0.weight[:, 0, ACTIONS.index('stop')] = 1.0
    return save_members(folder, model, Vocabulary(WORDS))


def save_wanderer(folder, members=2):
    """A real LAW checkpoint that never stops: forward, and ``right`` where forward is blocked.

    Output bias forward 20, right 10, nothing else: every sentence runs to max_steps.
    """
    return save_members(folder, preferring('right', members), Vocabulary(WORDS))


wanderer = made_once(save_wanderer, 'wanderer')


walker = made_once(save_walker, 'walker')


@lru_cache(maxsize=None)
def held_out_model():
    """The shipped vDev model for the held-out map, else a tiny one trained by ``law-nav train``."""
    shipped = REPO / 'models' / 'vdev' / HELD_OUT
    if any(shipped.glob('member-*.pt')):
        return shipped
    return trained_here('law_nav_tiny_', '--epochs', '5', '--limit', '1500')


def trained_here(prefix, *options):
    """A model folder trained by ``law-nav train`` in a new temporary folder: vDev with HELD_OUT
    held out, 2 members, hidden and embedding size 32, and ``options``."""
    out = Path(tempfile.mkdtemp(prefix=prefix))
    subprocess.run([*LAW_NAV, 'train', '--protocol', 'vdev', '--held-out', HELD_OUT, '--members', '2',
                    '--hidden', '32', '--emb', '32', *options, '--quiet', '--out', str(out)],
                   check=True, cwd=REPO, timeout=900, capture_output=True)
    return out


MANDARIN = REPO / 'models' / 'default-zh'   # the shipped Mandarin default, once it exists


@lru_cache(maxsize=None)
def mandarin_model(which):
    """A Mandarin model folder: 'tiny' is trained here by ``law-nav train --lang zh`` on 400
    sentences of the maps other than HELD_OUT (about a minute); 'shipped' is models/default-zh,
    or None while it has no member files."""
    if which == 'shipped':
        return MANDARIN if any(MANDARIN.glob('member-*.pt')) else None
    return trained_here('law_nav_tiny_zh_', '--lang', 'zh', '--epochs', '4', '--limit', '400')


READER_WORDS = ['go', 'forward', 'walk', 'left', 'right', 'turn', 'to', 'the', 'lamp']
MEANING = {'go': 0, 'forward': 0, 'walk': 0, 'left': 1, 'right': 2}   # embedding dim of a word
FORWARD, LEFT, RIGHT, STOP = (ACTIONS.index(a) for a in ('forward', 'left', 'right', 'stop'))


def save_reader(folder, members=2):
    """A real LAW checkpoint whose hand-set weights read three kinds of word.

    Every weight is zero but these, so the encoder and decoder LSTMs output 0, attention is uniform
    and the context z is the mean word embedding (F, L, R): F = share of go/forward/walk, L of
    left, R of right. With b = 1 if forward is blocked, hidden unit a is action a's logit:

        forward  3 F            left  3 L - 5 + 5 b        right  3 R - 5 + 5 b        stop  1

    so "go forward" walks to a wall and stops, "turn left" turns left while facing a wall, and a
    sentence without those words stops at once.
    """
    model = zeroed(Config(vocab_size=len(READER_WORDS) + 2, emb=4, hidden=4), members)
    vocab = Vocabulary(READER_WORDS)
    with torch.no_grad():
        for word, dim in MEANING.items():
            model.embed[:, vocab.index[word], dim] = 1.0
        for dim, action in enumerate((FORWARD, LEFT, RIGHT)):
            model.Lz.weight[:, dim, action] = 3.0
        for action in range(len(ACTIONS)):
            model.L0.weight[:, action, action] = 1.0
        model.L0.bias[..., STOP] = 1.0
        for action in (LEFT, RIGHT):
            model.E.bias[..., action] = -5.0
            model.E.weight[:, BLOCKED, action] = 5.0
    return save_members(folder, model, vocab)


reader = made_once(save_reader, 'reader')


def held_out_sample(examples, n, seed=4):
    """``n`` of ``examples`` on the held-out map, drawn with ``seed``."""
    return random.Random(seed).sample([e for e in examples if e.map == HELD_OUT], n)

"""Model files: one ``member-NN.pt`` per ensemble member, weights stored in fp16.

A file holds a plain dict {format, config, vocab, state, meta} and is read with
``torch.load(..., weights_only=True)``: nothing is unpickled beyond tensors and builtins.
"""
from pathlib import Path

import torch

from law_nav.model import LAW, Config
from law_nav.policy import Policy, Vocabulary

FORMAT = 'law_nav/member-1'


class ModelError(RuntimeError):
    """A model folder or file that cannot be used."""


def save_member(path, model, m, vocab, meta=None):
    """Write member ``m`` of ``model`` to ``path``."""
    state = {k: v.half() for k, v in model.member_state(m).items()}
    torch.save({'format': FORMAT, 'config': model.config.to_dict(), 'vocab': vocab.words[2:],
                'state': state, 'meta': dict(meta or {})}, path)


def load_member(path):
    """Read one member file; return (config, vocab words, state dict, meta)."""
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except FileNotFoundError:
        raise ModelError(f'model file not found: {path}') from None
    except Exception as e:   # truncated zip, pickle of another kind, random bytes
        raise ModelError(f'{path}: not a law_nav model file ({type(e).__name__}: {e})') from None
    if not isinstance(blob, dict) or blob.get('format') != FORMAT:
        raise ModelError(f'{path}: not a law_nav model file (expected format {FORMAT})')
    return Config(**blob['config']), blob['vocab'], blob['state'], blob['meta']


def load_policy(folder):
    """Load every ``member-*.pt`` in ``folder`` as one batched ensemble Policy."""
    files = sorted(Path(folder).glob('member-*.pt'))
    if not files:
        raise ModelError(f'no member-*.pt model files in {folder}')
    members = [load_member(f) for f in files]
    config, words = members[0][0], members[0][1]
    if any(m[0] != config or m[1] != words for m in members):
        raise ModelError(f'{folder}: members differ in config or vocabulary')
    try:
        model = LAW.stack(config, [m[2] for m in members])
    except (RuntimeError, KeyError) as e:
        raise ModelError(f'{folder}: weights do not fit the config ({e})') from None
    return Policy(model, Vocabulary(words))

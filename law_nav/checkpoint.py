"""Model files: one ``member-NN.pt`` per ensemble member, weight matrices stored in int8.

A file holds a plain dict {format, config, vocab, state, meta} and is read with
``torch.load(..., weights_only=True)``: nothing is unpickled beyond tensors and builtins.
Each weight matrix W (members, rows, cols) is stored as int8 q with one fp16 scale per column,
W ~ q * absmax_col(W) / 127 (half the size of fp16: 70 members fit in 40 MB); small tensors
(biases) stay fp16. ``int8=False`` stores everything in fp16.
``meta['lang']`` is the instruction language the member was trained on (``law_nav.corpus.LANGUAGES``);
files from before it was stored are English.
"""
import json
import shutil
from functools import lru_cache
from pathlib import Path

import torch

from law_nav.features import NUM_FEATURES
from law_nav.model import LAW, Config
from law_nav.model_files import ModelError, lang_of, member_files, model_folder
from law_nav.policy import PAD, UNK, Policy, Vocabulary

FORMAT = 'law_nav/member-2'
SMALL = 1024   # tensors with fewer elements are kept in fp16


def quantize(w):
    """Return {'int8': q, 'scale': s} with w ~ q * s, one scale per column (the last dim)."""
    scale = (w.abs().amax(-2, keepdim=True) / 127).clamp_min(1e-12)
    return {'int8': torch.round(w / scale).to(torch.int8), 'scale': scale.half()}


def dequantize(v):
    """Invert ``quantize`` (or widen an fp16 tensor) to float32."""
    return v['int8'].float() * v['scale'].float() if isinstance(v, dict) else v.float()


def save_member(path, model, m, vocab, meta=None, int8=True):
    """Write member ``m`` of ``model`` to ``path``."""
    state = {k: quantize(v) if int8 and v.numel() >= SMALL else v.half()
             for k, v in model.member_state(m).items()}
    torch.save({'format': FORMAT, 'config': model.config.to_dict(), 'vocab': vocab.words[2:],
                'state': state, 'meta': dict(meta or {})}, path)


MAX_SIZE = 100_000             # largest vocabulary, embedding or hidden size a file may declare
MAX_WEIGHTS = 50_000_000       # weights one member may have (the shipped ones: about 0.5 million)


def load_member(path):
    """Read one member file; return (config, vocab words, state dict, meta).

    The file is untrusted: it is read with ``weights_only=True`` and checked against what its
    own config implies (every weight present with its shape, finite, a vocabulary of
    ``vocab_size - 2`` distinct words); anything else is a ModelError naming the problem.
    """
    blob = read_blob(path, FORMAT)
    try:
        return check_member(blob)
    except ModelError as e:
        raise ModelError(f'{path}: {e}') from None


def read_blob(path, fmt):
    """The dict in file ``path`` (``torch.load(..., weights_only=True)``), whose format is ``fmt``."""
    try:
        blob = torch.load(path, map_location='cpu', weights_only=True)
    except FileNotFoundError:
        raise ModelError(f'model file not found: {path}') from None
    except Exception as e:   # truncated zip, pickle of another kind, random bytes
        raise ModelError(f'{path}: not a law_nav model file ({unreadable(e)})') from None
    if not isinstance(blob, dict) or blob.get('format') != fmt:
        raise ModelError(f'{path}: not a law_nav model file (expected format {fmt})')
    return blob


def check_member(blob):
    """(config, words, state, meta) of a loaded member dict, or ModelError saying what is wrong."""
    missing = [k for k in ('config', 'vocab', 'state', 'meta') if k not in blob]
    if missing:
        raise ModelError(f'malformed model file: no {", ".join(missing)}')
    config, words, meta = blob['config'], blob['vocab'], blob['meta']
    if not isinstance(config, dict) or not isinstance(meta, dict):
        raise ModelError('malformed model file: config and meta must be dicts')
    try:
        config = Config(**config)
    except (TypeError, ValueError) as e:
        raise ModelError(f'malformed config ({e})') from None
    sizes = ('vocab_size', 'emb', 'hidden', 'features') + (('buckets',) if config.buckets else ())
    check_sizes(config, sizes,
                (config.vocab_size + config.buckets) * config.emb
                + 16 * config.hidden * (config.emb + 2 * config.hidden))
    if config.features != NUM_FEATURES:
        raise ModelError(f'the model reads {config.features} world features; law_nav has {NUM_FEATURES}')
    words = check_vocab(words, config.vocab_size)
    expected = expected_shapes(tuple(config.to_dict().items()))
    return config, words, check_weights(blob['state'], expected), meta


def check_sizes(config, names, rough):
    """ModelError unless each size ``names`` of ``config`` is in 1..MAX_SIZE, ``rough`` <= MAX_WEIGHTS.

    ``rough`` is about how many weights one member of that config has.
    """
    for name in names:
        value = getattr(config, name)
        if isinstance(value, bool) or not isinstance(value, int) or not 0 < value <= MAX_SIZE:
            raise ModelError(f'malformed config: {name} must be an integer in 1..{MAX_SIZE}, not {value!r}')
    if rough > MAX_WEIGHTS:
        raise ModelError(f'malformed config: sizes for about {rough} weights per member (at most '
                         f'{MAX_WEIGHTS})')


def check_vocab(words, vocab_size):
    """``words`` if they are ``vocab_size - 2`` distinct strings besides PAD and UNK, else ModelError."""
    if not isinstance(words, list) or not all(isinstance(w, str) for w in words):
        raise ModelError('malformed vocabulary: it must be a list of words')
    if len(words) != vocab_size - 2 or len(set(words)) != len(words) or {PAD, UNK} & set(words):
        raise ModelError(f'the vocabulary has {len(words)} words ({len(set(words))} distinct), '
                         f'the config vocab_size {vocab_size} needs {vocab_size - 2} '
                         f'distinct words besides {PAD} and {UNK}')
    return words


@lru_cache(maxsize=8)
def expected_shapes(config_items):
    """{weight name: shape} of one member of a model with this config (its sizes are bounded)."""
    return {k: v.shape for k, v in LAW(Config(**dict(config_items)), 1).state_dict().items()}


def check_weights(stored, expected):
    """The float32 weights of ``stored``, checked against ``expected`` {name: shape}."""
    if not isinstance(stored, dict) or set(stored) != set(expected):
        keys = set(stored) if isinstance(stored, dict) else set()
        raise ModelError(f'malformed weights: missing {sorted(set(expected) - keys)[:3]}, '
                         f'unexpected {sorted(map(str, keys - set(expected)))[:3]}')
    state = {}
    for k, v in stored.items():
        try:
            w = dequantize(v)
        except (KeyError, AttributeError, TypeError, RuntimeError) as e:
            raise ModelError(f'malformed weights: {k} ({type(e).__name__}: {e})') from None
        if w.shape != expected[k]:
            raise ModelError(f'malformed weights: {k} has shape {tuple(w.shape)}, the config '
                             f'needs {tuple(expected[k])}')
        if not torch.isfinite(w.sum()):   # one pass: a NaN or infinity makes the sum one
            raise ModelError(f'malformed weights: {k} is not finite (NaN, infinity or overflowing)')
        state[k] = w
    return state


def unreadable(error):
    """Why ``torch.load(..., weights_only=True)`` failed, in a few words.

    Never torch's advice to load the file without ``weights_only``: a law_nav model never needs it.
    """
    text = str(error)
    if 'Unsupported global' in text or 'allowed global' in text:
        return 'it holds Python objects other than tensors and plain data, which are never loaded'
    if 'WeightsUnpickler' in text or 'load key' in text or 'magic number' in text:
        return 'not a torch checkpoint'
    if 'zip archive' in text or 'central directory' in text:
        return 'not a torch checkpoint, or a truncated one'
    return f'unreadable: {type(error).__name__}'


def check_models(folder):
    """Raise ModelError unless ``folder`` holds member files and the first one is a law_nav model."""
    load_member(member_files(folder)[0])


def load_policy(folder, members=None):
    """Load every ``member-*.pt`` in ``folder`` (or the first ``members``) as one batched Policy.

    A relative ``folder`` not found here is looked up in the installed package (``model_folder``).
    """
    folder = model_folder(folder)
    files = member_files(folder)[:members]
    members = [load_member(f) for f in files]
    config, words = members[0][0], members[0][1]
    if any(m[0] != config or m[1] != words for m in members):
        raise ModelError(f'{folder}: members differ in config or vocabulary')
    try:
        model = LAW.stack(config, [m[2] for m in members])
    except (RuntimeError, KeyError) as e:
        raise ModelError(f'{folder}: weights do not fit the config ({e})') from None
    langs = {lang_of(m[3]) for m in members}
    if len(langs) > 1:
        raise ModelError(f'{folder}: members differ in instruction language ({", ".join(sorted(langs))})')
    return Policy(model, Vocabulary(words, config.buckets), langs.pop(), members[0][3])


def folder_lang(folder):
    """The instruction language of the first ``member-*.pt`` in ``folder`` (ModelError if none)."""
    return lang_of(load_member(member_files(folder)[0])[3])


SLICE_OPTIONS = ('member_range', 'members', 'threads')   # options slices of one ensemble may differ in


def merge(out, slices):
    """Join ensemble slices (folders written by ``law-nav train --member-range``) into folder ``out``.

    Every member file is copied as it is; the slices must share the config, vocabulary and training
    options (bar ``SLICE_OPTIONS``) and no member number may repeat. ``train.jsonl`` gets one line per
    epoch with every member's validation accuracy in member order. Return the member numbers.
    """
    files, starts = {}, {}
    first = None
    for folder in map(Path, slices):
        found = sorted(folder.glob('member-*.pt'))
        if not found:
            raise ModelError(f'no member-*.pt model files in {folder}')
        for f in found:
            config, words, _, meta = load_member(f)
            options = {k: v for k, v in meta.get('options', {}).items() if k not in SLICE_OPTIONS}
            key = (config, words, lang_of(meta), options)
            first = first or (key, f)
            if key != first[0]:
                raise ModelError(f'{f} was not trained like {first[1]} '
                                 '(config, vocabulary or options differ)')
            m = meta.get('member', int(f.stem.split('-')[1]))
            if m in files:
                raise ModelError(f'member {m} is in both {files[m].parent} and {folder}')
            files[m] = f
            starts[folder] = min(m, starts.get(folder, m))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob('member-*.pt'):
        old.unlink()
    for m, f in sorted(files.items()):
        shutil.copyfile(f, out / f'member-{m:02d}.pt')
    merge_logs(out / 'train.jsonl', [s / 'train.jsonl' for s in sorted(starts, key=starts.get)])
    return sorted(files)


def merge_logs(path, logs):
    """One ``train.jsonl`` from the slices' logs: per epoch, the members' accuracies side by side."""
    runs = [[json.loads(line) for line in open(log)] for log in logs if log.exists()]
    if not runs:
        return
    with open(path, 'w') as out:
        for records in zip(*runs):
            acc = [a for r in records for a in r['valid_accuracy_members']]
            loss = sum(r['loss'] * len(r['valid_accuracy_members']) for r in records) / len(acc)
            out.write(json.dumps({'epoch': records[0]['epoch'], 'loss': loss,
                                  'valid_accuracy': sum(acc) / len(acc), 'valid_accuracy_members': acc,
                                  'seconds': max(r['seconds'] for r in records), 'slices': len(records)})
                      + '\n')

"""Weight files, whoever's they are (follower members, speakers): int8 storage and untrusted reading.

Each weight matrix W (members, rows, cols) is stored as int8 q with one fp16 scale per column,
W ~ q * absmax_col(W) / 127; small tensors (biases) stay fp16. A file is read with
``torch.load(..., weights_only=True)`` and every size, word and weight it declares is checked before
use: anything wrong is a ModelError naming the problem.
"""
import torch

from law_nav.model_files import ModelError

SMALL = 1024   # tensors with fewer elements are kept in fp16


def quantize(w):
    """Return {'int8': q, 'scale': s} with w ~ q * s, one scale per column (the last dim)."""
    scale = (w.abs().amax(-2, keepdim=True) / 127).clamp_min(1e-12)
    return {'int8': torch.round(w / scale).to(torch.int8), 'scale': scale.half()}


def dequantize(v):
    """Invert ``quantize`` (or widen an fp16 tensor) to float32."""
    return v['int8'].float() * v['scale'].float() if isinstance(v, dict) else v.float()


MAX_SIZE = 100_000             # largest vocabulary, embedding or hidden size a file may declare
MAX_WEIGHTS = 50_000_000       # weights one member may have (the shipped ones: about 0.5 million)


def save_file(path, fmt, model, m, vocab, meta=None, int8=True):
    """Write member ``m`` of ``model`` to ``path``: {format ``fmt``, config, vocab, state, meta}.

    Weight matrices are stored in int8 (``quantize``) unless ``int8`` is False; the rest in fp16.
    """
    state = {k: quantize(v) if int8 and v.numel() >= SMALL else v.half()
             for k, v in model.member_state(m).items()}
    torch.save({'format': fmt, 'config': model.config.to_dict(), 'vocab': vocab.words[2:],
                'state': state, 'meta': dict(meta or {})}, path)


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


def check_vocab(words, vocab_size, reserved):
    """``words`` if they are ``vocab_size - 2`` distinct strings, else ModelError.

    ``reserved`` are the two words ids 0 and 1 stand for (``policy.PAD`` and ``policy.UNK``).
    """
    if not isinstance(words, list) or not all(isinstance(w, str) for w in words):
        raise ModelError('malformed vocabulary: it must be a list of words')
    if len(words) != vocab_size - 2 or len(set(words)) != len(words) or set(reserved) & set(words):
        raise ModelError(f'the vocabulary has {len(words)} words ({len(set(words))} distinct), '
                         f'the config vocab_size {vocab_size} needs {vocab_size - 2} '
                         f'distinct words besides {reserved[0]} and {reserved[1]}')
    return words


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

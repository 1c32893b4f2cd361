"""Model files: one ``member-NN.pt`` per ensemble member, weight matrices stored in int8.

A file holds a plain dict {format, config, vocab, state, meta} and is read with
``torch.load(..., weights_only=True)``: nothing is unpickled beyond tensors and builtins.
Each weight matrix W (members, rows, cols) is stored as int8 q with one fp16 scale per column,
W ~ q * absmax_col(W) / 127 (half the size of fp16: 70 members fit in 40 MB); small tensors
(biases) stay fp16 (``law_nav.weights``). ``int8=False`` stores everything in fp16.
``meta['lang']`` is the instruction language the member was trained on (``law_nav.corpus.LANGUAGES``);
files from before it was stored are English.
"""
import json
import sys
from functools import lru_cache

from law_nav.features import NUM_FEATURES
from law_nav.model import LAW, Config
from law_nav.model_files import ModelError, lang_of, member_files, model_folder
from law_nav.policy import PAD, UNK, Policy, Vocabulary
from law_nav.weights import check_sizes, check_vocab, check_weights, read_blob, save_file

FORMAT = 'law_nav/member-2'


def save_member(path, model, m, vocab, meta=None, int8=True):
    """Write member ``m`` of ``model`` to ``path``."""
    save_file(path, FORMAT, model, m, vocab, meta, int8)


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
    words = check_vocab(words, config.vocab_size, (PAD, UNK))
    expected = expected_shapes(tuple(config.to_dict().items()))
    return config, words, check_weights(blob['state'], expected), meta


@lru_cache(maxsize=8)
def expected_shapes(config_items):
    """{weight name: shape} of one member of a model with this config (its sizes are bounded)."""
    return {k: v.shape for k, v in LAW(Config(**dict(config_items)), 1).state_dict().items()}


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


def check_folders(folders):
    """``check_models`` of each folder; return the language of the first (``folder_lang``)."""
    for folder in folders:
        check_models(folder)
    return folder_lang(folders[0])


if __name__ == '__main__':
    # python -m law_nav.checkpoint DIR...: ``check_folders`` for a process that never imports torch
    # (``record.checked_language``); one JSON line, {"lang": ...} or {"error": the ModelError}.
    try:
        print(json.dumps({'lang': check_folders(sys.argv[1:])}))
    except ModelError as e:
        print(json.dumps({'error': str(e)}))

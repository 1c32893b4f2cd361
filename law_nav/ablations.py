"""Table 2 of the paper: the model-component ablations, trained with the full model's own recipe.

Each ablation is the vDev protocol with one switch of ``law-nav train`` changed; its folds live in
``<models>/ablations/<key>/<map>``. Their checkpoints need not ship (``.gitignore`` keeps them out);
``train.jsonl`` and ``fold.json`` do, and ``law-nav report`` evaluates the ablations whose
checkpoints are present and otherwise keeps the numbers of its previous run. The training command
of a fold is the full model's fold (``<models>/vdev/<map>``) as it was trained, the switch changed
(``report.render.train_command``; ``report.measure.recipe_differences`` compares the recipes).
"""
import json
from dataclasses import dataclass
from pathlib import Path

from law_nav.checkpoint import load_member
from law_nav.corpus import MAPS
from law_nav.folds import FOLD_FILE

FOLDER = 'ablations'
FULL = 'full'
MEMBERS = 5      # the ablations' ensemble size per fold (the full model ships 10)


@dataclass(frozen=True)
class Ablation:
    """One row of Table 2: its key (folder name), label, training switches, and the paper's numbers."""

    key: str
    label: str
    switches: tuple          # ((option, value), ...) of law-nav train
    paper: tuple             # (single, multi) accuracy in %, Mei et al. 2016, Table 2


ABLATIONS = (
    Ablation(FULL, 'Full model', (), (69.98, 26.07)),
    Ablation('high-aligner', 'High-level aligner (attention over h_j only)', (('aligner', 'high'),),
             (68.09, 24.79)),
    Ablation('no-aligner', 'No aligner (uniform attention)', (('aligner', 'none'),), (68.05, 25.04)),
    Ablation('uni-encoder', 'Unidirectional encoder', (('encoder', 'uni'),), (67.44, 24.50)),
    Ablation('no-encoder', 'No encoder (attention over the word embeddings)', (('encoder', 'none'),),
             (61.63, 16.67)),
)


def folder(models, ablation):
    """Where ``ablation``'s folds are: the full model is the shipped vDev ensemble."""
    return Path(models) / 'vdev' if ablation.key == FULL else Path(models) / FOLDER / ablation.key


def fold_record(fold):
    """What a fold folder says about its training: fold.json, else a member file's meta, else None."""
    if (fold / FOLD_FILE).exists():
        return json.loads((fold / FOLD_FILE).read_text())
    files = sorted(fold.glob('member-*.pt'))
    if files:
        meta = [load_member(f)[3] for f in files]
        return {**{k: v for k, v in meta[0].items() if k not in ('epoch', 'valid_accuracy')},
                'members': [{'epoch': m['epoch'], 'valid_accuracy': m['valid_accuracy']} for m in meta]}
    return None


def status(models, ablation):
    """{map: 'checkpoints' | 'log' | 'missing'} for the folds of ``ablation``."""
    out = {}
    for name in MAPS:
        fold = folder(models, ablation) / name
        out[name] = 'checkpoints' if any(fold.glob('member-*.pt')) else \
            'log' if (fold / 'train.jsonl').exists() else 'missing'
    return out


def sizes(models, ablation):
    """The member counts of ``ablation``'s folds that hold checkpoints (a set)."""
    return {n for name in MAPS if (n := len(list((folder(models, ablation) / name).glob('member-*.pt'))))}


def recipe(models, name):
    """The options the full model's fold ``name`` was trained with (None if it is not there)."""
    record = fold_record(Path(models) / 'vdev' / name)
    return None if record is None else dict(record['options'])


def flags(parser, options, out):
    """Command-line words for ``options`` (a dict of dests): those that differ from the defaults."""
    words = ['--protocol', str(options.get('protocol', 'vdev'))]
    if options.get('held_out'):
        words += ['--held-out', str(options['held_out'])]
    for action in parser._actions:
        dest = action.dest
        if dest in ('protocol', 'held_out', 'out', 'help', 'quiet') or dest not in options:
            continue
        value = options[dest]
        if value == action.default or not action.option_strings:
            continue
        flag = action.option_strings[0]
        if action.nargs == 0:                  # a switch (store_true or --x / --no-x)
            negative = '--no-' + flag[2:]
            words += [flag] if value else ([negative] if negative in action.option_strings else [])
        else:
            words += [flag, str(value)]
    return words + ['--out', str(out), '--quiet']

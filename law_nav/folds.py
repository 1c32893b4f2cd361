"""Folds of the corpus (Mei et al. 2016, "Training Details"): train, validation and test sets.

Which model folder decodes a map (``fold_folder``), the test examples of a map (``examples_of``),
and the training set's augmentation.

Protocols, by map:
  vdev     hold out one map; the two training maps are split 90/10 into train/validation BY
           PARAGRAPH (seeded), so repeated sentences of one paragraph never straddle the split;
           or, map-like, BY REGION (``split_by_region``): validation routes lie in a part of each
           training map that no training route enters.
  vtest    hold out one map; train on all of both other maps; pick the stopping epoch on the test map.
  default  train on all three maps with a 90/10 paragraph split (the planner's default models).
``with_mirror_images`` adds the mirror image of every training sentence (``corpus.mirror``);
``with_start_headings`` adds its other start-heading readings. ``paragraph_pairs`` builds, from the
training paragraphs, one example per two consecutive sentences (``--paragraph-pairs``).
"""
import random
from dataclasses import replace

from law_nav import corpus
from law_nav.model_files import ModelError, model_folder

PROTOCOLS = ('vdev', 'vtest', 'default')
STARTS = ('paragraph', 'sentence')    # where a paragraph starts (examples_of); the first is strict
SEGMENTATIONS = ('gold', 'planner', 'joined')   # the corpus's sentences, the planner's splitter's, or one
HEADINGS = tuple(corpus.START_HEADINGS) + ('all',)
VALIDATION_SPLITS = ('paragraphs', 'region')   # how training maps give validation (fold_data)
REGION_FRACTION = 0.25   # of a map's route cells held out by split_by_region
REORIENTS = ('off', 'unknown', 'all')  # which beam searches start facing all four ways (reorient_flags)
FOLD_FILE = 'fold.json'   # what a fold was trained from, beside its log: kept when the models are not


def paragraph_of(example):
    """The paragraph (instruction file) a sentence id belongs to: '12-3' -> '12'."""
    return example.id.split('-')[0]


def split_by_paragraph(examples, seed, fraction=0.1):
    """Split into (train, validation) so that every paragraph falls wholly on one side."""
    paragraphs = sorted({paragraph_of(e) for e in examples}, key=int)
    random.Random(seed).shuffle(paragraphs)
    held = set(paragraphs[:round(fraction * len(paragraphs))])
    return ([e for e in examples if paragraph_of(e) not in held],
            [e for e in examples if paragraph_of(e) in held])


def cells_of(example):
    """The (x, y) cells an example's route visits."""
    return {(p.x, p.y) for p in example.path}


def held_regions(examples, seed, fraction=REGION_FRACTION):
    """{map: the cells held out of it}: round(``fraction`` * n) of its n route cells.

    The cells nearest (Manhattan distance, ties by cell) to one cell of the map drawn with ``seed``.
    """
    rng = random.Random(seed)
    regions = {}
    for name in sorted({e.map for e in examples}):
        cells = sorted(set().union(*(cells_of(e) for e in examples if e.map == name)))
        cx, cy = rng.choice(cells)
        nearest = sorted(cells, key=lambda c: (abs(c[0] - cx) + abs(c[1] - cy), c))
        regions[name] = set(nearest[:round(fraction * len(cells))])
    return regions


def split_by_region(examples, seed, fraction=REGION_FRACTION):
    """Split into (train, validation) by a region of each map (``held_regions``), map-like.

    Validation: the sentences whose route lies wholly in the region; train: those that never enter
    it; a sentence crossing its edge is in neither. So no training route visits a validation cell,
    as on an unseen map (the paragraph split's validation routes run where training routes run).
    """
    regions = held_regions(examples, seed, fraction)
    return ([e for e in examples if not cells_of(e) & regions[e.map]],
            [e for e in examples if cells_of(e) <= regions[e.map]])


def fold_data(protocol, held_out, seed, policy='right', lang='en', validation_split='paragraphs'):
    """Return (train, validation) single-sentence examples with legal gold actions.

    The split depends on the ids only, so an English and a Mandarin fold hold the same sentences.
    ``validation_split`` (vdev, default): ``split_by_paragraph`` or ``split_by_region``.
    """
    if validation_split not in VALIDATION_SPLITS:
        raise ValueError(f'unknown validation split {validation_split!r}; use one of {VALIDATION_SPLITS}')
    if protocol == 'vtest':
        usable = [e for e in corpus.load_single(policy, lang) if e.actions is not None]
        return [e for e in usable if e.map != held_out], [e for e in usable if e.map == held_out]
    split = split_by_region if validation_split == 'region' else split_by_paragraph
    return split(training_maps_examples(protocol, held_out, policy, lang), seed)


def training_maps_examples(protocol, held_out, policy='right', lang='en'):
    """The single sentences with legal gold actions of a fold's training maps (all maps for default)."""
    return [e for e in corpus.load_single(policy, lang) if e.actions is not None
            and (protocol == 'default' or e.map != held_out)]


def with_start_headings(examples, names=tuple(corpus.START_HEADINGS)):
    """The examples, and each unknown-start one also from the other start headings ``names``.

    The corpus convention starts them at h - 90 (first action ``right``); the copies start at h,
    h + 90 and h + 180 with the turns that face h, so "face the X" is learnt from the views.
    """
    out = []
    for e in examples:
        out += [corpus.with_start_heading(e, n) for n in names] if corpus.unknown_start(e) else [e]
    return out


def paragraph_pairs(train, lang='en'):
    """Two-sentence examples from the paragraphs whose sentences are all in ``train``: (pairs, skipped).

    For each consecutive pair (i, i + 1) of gold sentences of such a paragraph, one example whose
    tokens are sentence i's followed by sentence i + 1's and whose route is sentence i's followed by
    sentence i + 1's, so sentence i + 1 is learnt from the pose sentence i leaves the robot in. A pair
    is kept only if the poses chain (sentence i ends exactly where sentence i + 1 starts, heading
    included); ``skipped`` counts the others. Only ids in ``train`` are used, so a fold's validation
    and test sentences (and paragraphs with any sentence outside ``train``) never enter.
    """
    by = {e.id: e for e in train}
    pairs, skipped = [], 0
    for p in corpus.load_paragraphs(lang=lang):
        if not p.sentence_ids or not all(i in by for i in p.sentence_ids):
            continue
        for a, b in zip((by[i] for i in p.sentence_ids), (by[i] for i in p.sentence_ids[1:])):
            if a.map != b.map or a.path[-1] != b.path[0]:
                skipped += 1
                continue
            pairs.append(replace(a, id=f'{a.id}+{b.id}', text=f'{a.text} {b.text}',
                                 tokens=a.tokens + b.tokens, path=a.path + b.path[1:],
                                 actions=a.actions[:-1] + b.actions, sentence_ids=[a.id, b.id],
                                 raw_path=list(a.raw_path) + [tuple(q) for q in b.path[1:]]))
    return pairs, skipped


def without_copies_of(valid, train):
    """The validation examples whose (map, tokens, path) does not occur in ``train``."""
    seen = {(e.map, tuple(e.tokens), tuple(e.path)) for e in train}
    return [e for e in valid if (e.map, tuple(e.tokens), tuple(e.path)) not in seen]


def with_mirror_images(examples):
    """The examples followed by their mirror images (``corpus.mirror``) whose paths are legal."""
    return list(examples) + [m for m in map(corpus.mirror, examples) if m.actions is not None]


def reorient_flags(examples, reorient='off'):
    """One flag per (corpus example, sentences): whether it is searched from all four headings.

    'unknown': the examples whose corpus start heading is unknown (every paragraph, 701 sentences),
    'all': every example, 'off': none (``beam_search.start_beam``).
    """
    if reorient not in REORIENTS:
        raise ValueError(f'unknown reorientation {reorient!r}; use one of {REORIENTS}')
    return [reorient == 'all' or (reorient == 'unknown' and corpus.unknown_start(e)) for e, _ in examples]


def fold_sets(protocol, held_out, seed, lang='en', limit=None, mirror=False, validation_split='paragraphs'):
    """The follower's fold (``fold_data``): (train, validation minus copies of train sentences).

    ``limit`` keeps the first N of each part; ``mirror`` adds the training sentences' mirror images.
    """
    train_set, valid_set = (part[:limit] for part in fold_data(protocol, held_out, seed, lang=lang,
                                                               validation_split=validation_split))
    valid_set = without_copies_of(valid_set, train_set)
    return (with_mirror_images(train_set) if mirror else train_set), valid_set


def examples_of(task, name, start='paragraph', heading='convention', segmentation='gold', lang='en'):
    """The single sentences or paragraphs of map ``name``, each with its list of token lists.

    ``heading``: sentences and paragraphs that start with an unknown heading (-1) start at h + offset
    (``corpus.START_HEADINGS``; 'convention' is the corpus's h - 90), h their first known heading.
    Paragraphs (all 706): with ``start='paragraph'`` (strict) at the first pose of their own
    Paragraph.xml path; with ``'sentence'`` where their first sentence starts, as in the authors'
    data (NeuralWalker's ``cleanpath`` concatenates the sentences' paths). The two differ in 122.
    ``segmentation='gold'`` follows the corpus's sentences (the 4 paragraphs without any run on their
    own text, split by the planner's splitter); ``'planner'`` splits every paragraph's own text with
    the planner's splitter, as a user sends it; ``'joined'``: the corpus's sentences as one sequence
    (``as_one_sentence``), so the decoder's state runs across their ends. The goal is always the end
    of the paragraph's path.
    ``lang`` picks the corpus translation (same ids, maps and paths).
    """
    sentences = {e.id: e for e in corpus.load_single(lang=lang)}
    if task == 'single':
        return [(corpus.with_start_heading(e, heading), [e.tokens])
                for e in sentences.values() if e.map == name]
    if start not in STARTS:
        raise ValueError(f'unknown paragraph start {start!r}; use one of {STARTS}')
    out = []
    for p in corpus.load_paragraphs(lang=lang):
        if p.map != name:
            continue
        first = sentences[p.sentence_ids[0]] if p.sentence_ids and start == 'sentence' else p
        begin = corpus.with_start_heading(first, heading).start
        if segmentation != 'planner' and p.sentence_ids:
            words = [sentences[i].tokens for i in p.sentence_ids]
        else:
            split = corpus.language(lang)
            words = [split.tokenize(s) for s in split.split_sentences(p.text)] or [p.tokens]
        out.append((replace(p, start=begin), words))
    return as_one_sentence(out) if segmentation == 'joined' else out


def as_one_sentence(examples):
    """The (example, sentences) pairs with each example's sentences as one token sequence."""
    return [(e, [[w for s in sentences for w in s]]) for e, sentences in examples]


def fold_folder(models, name, files='member-*.pt'):
    """The model folder that decodes map ``name`` (``models`` as ``checkpoint.model_folder`` finds it)."""
    models = model_folder(models)
    return models if not models.is_dir() or any(models.glob(files)) else models / name


def validation(meta, task='single'):
    """The validation instructions of the fold a follower was trained on (its ``meta``).

    Single: the fold's validation sentences minus copies of training sentences. Multi: the paragraphs
    of the validation split, from their own first pose (strict), in the corpus's sentences; with the
    region split, those whose sentences are all validation ones and whose own path lies in the
    region too. Each is (corpus example, sentences).
    """
    if meta.get('protocol') not in ('vdev', 'default'):
        raise ModelError(f'validation instructions need a follower trained with a validation split '
                         f'(protocol vdev or default), not {meta.get("protocol")!r}')
    options = meta.get('options', {})
    fold = meta['protocol'], meta.get('held_out'), options.get('seed', 0)
    lang, split = meta.get('lang', 'en'), options.get('validation_split', 'paragraphs')
    if task == 'single':
        return [(e, [e.tokens]) for e in fold_sets(*fold, lang, validation_split=split)[1]]
    valid = fold_data(*fold, lang=lang, validation_split=split)[1]
    sentences = corpus.by_id('single', lang)
    paragraphs = [p for p in corpus.load_paragraphs(lang=lang) if p.sentence_ids]
    if split == 'region':
        ids = {e.id for e in valid}
        regions = held_regions(training_maps_examples(*fold[:2], lang=lang), fold[2])
        kept = [p for p in paragraphs if all(i in ids for i in p.sentence_ids)
                and cells_of(p) <= regions.get(p.map, set())]
    else:
        held = {paragraph_of(e) for e in valid}
        kept = [p for p in paragraphs if p.id in held]
    return [(p, [sentences[i].tokens for i in p.sentence_ids]) for p in kept]

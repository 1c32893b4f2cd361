"""The SAIL instruction corpus (Chen & Mooney 2011): typed single-sentence and paragraph examples.

The XML files are read from ``$LAW_NAV_DATA/instructions/chen_mooney`` and never copied.

Unknown start heading: corpus paths may start at ``(x, y, -1)``, a turn of unknown size to the
first known heading h. ``resolve_start`` turns that into a concrete pose. The default policy,
``right``, matches the authors' preprocessing (NeuralWalker): start facing h - 90, so the first
gold action is one ``right`` turn. ``drop`` starts at h (no turn); ``zero`` starts at heading 0 and
adds the fewest turns to reach h.

Languages (``LANGUAGES``): ``en`` reads SingleSentence.xml / Paragraph.xml, ``zh`` the Mandarin
translation SingleSentence_Mandarin.xml / Paragraph_Mandarin.xml (same ids, maps and paths). Each
language has its tokenizer and sentence splitter, shared by training, evaluation and the planner.
"""
import ast
import re
import unicodedata
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from functools import lru_cache

from law_nav_sim import generated
from law_nav_sim.world import (
    CORPUS_WORLDS,
    MIRROR,
    STEP,
    Pose,
    WorldError,
    data_root,
    load_world,
    mirror_pose,
    missing_corpus_message,
)

MAPS = tuple(CORPUS_WORLDS)   # the corpus maps, in the order every table and report lists them
START_POLICIES = ('right', 'drop', 'zero')
START_HEADINGS = {'convention': -90, 'h': 0, 'h+90': 90, 'h+180': 180}   # offsets from h
TURNS_TO_H = {-90: ['right'], 0: [], 90: ['left'], 180: ['left', 'left']}
TOKEN = re.compile(r"[\w'-]+")
SWAP = {'left': 'right', 'right': 'left'}


def tokenize(text):
    """Lower-case raw words (letters, digits, apostrophes, hyphens); no spelling correction."""
    return [t for t in TOKEN.findall(text.lower()) if t.strip("'-")]


# "this is position 4", "this is p-3", "here is 2": a sentence that only names the place reached.
# The corpus's own segmentation leaves them out of the sentences (233 paragraphs end with one).
POSITION_LABEL = re.compile(r"(this|here|that)( \w+)? (is|will be|should be)( at)?"
                            r"( (position|postion|pos|p))?[ -]?(\d+|one|two|three|four|five|six|seven)")


def split_sentences(text):
    """Split a paragraph into sentences at newlines and . ! ?; drop empty pieces and position labels.

    A sentence that only names the position reached (``POSITION_LABEL``) is no instruction; it is
    dropped unless nothing else is left.
    """
    pieces = [s.strip() for s in re.split(r'[.!?\n]+', text) if tokenize(s)]
    moves = [s for s in pieces if not POSITION_LABEL.fullmatch(' '.join(tokenize(s)))]
    return moves or pieces


ZH_TOKEN = re.compile(r'[a-z0-9\u00c0-\u024f]+|[^\W\d_a-z\u00c0-\u024f]')
ZH_SENTENCE_END = re.compile(r'[。！？；.!?;\n]+')


def tokenize_zh(text):
    """Mandarin: one token per character; runs of Latin letters and digits stay words (lower-cased).

    Full-width letters and digits count as their ASCII forms (NFKC); punctuation is dropped.
    """
    return ZH_TOKEN.findall(unicodedata.normalize('NFKC', text).lower())


def split_sentences_zh(text):
    """Split a Mandarin paragraph into sentences; drop pieces without a token.

    Sentences end at 。！？； at . ! ? ; (Paragraph_Mandarin.xml ends its sentences with '.') and at
    newlines.
    """
    return [s.strip() for s in ZH_SENTENCE_END.split(text) if tokenize_zh(s)]


@dataclass(frozen=True)
class Language:
    """What depends on the instruction language: corpus files, tokenizer, splitter, mirror words."""

    code: str
    name: str
    files: tuple             # (single-sentence file, paragraph file)
    tokenize: object
    split_sentences: object
    swap: tuple              # (regex, {word: its mirror word}) for corpus.mirror


LANGUAGES = {
    'en': Language('en', 'English', ('SingleSentence.xml', 'Paragraph.xml'), tokenize, split_sentences,
                   (r'\b(left|right)\b', SWAP)),
    'zh': Language('zh', 'Mandarin', ('SingleSentence_Mandarin.xml', 'Paragraph_Mandarin.xml'),
                   tokenize_zh, split_sentences_zh, ('([左右])', {'左': '右', '右': '左'})),
}


def language(code):
    """The Language of ``code`` ('en' or 'zh'); ValueError for any other."""
    try:
        return LANGUAGES[code]
    except (KeyError, TypeError):
        raise ValueError(f'unknown language {code!r}; use one of {", ".join(LANGUAGES)}') from None


@dataclass
class Example:
    """One instruction with its start pose, gold path and gold actions (ending in ``stop``)."""

    id: str
    map: str                       # 'grid' | 'jelly' | 'l'
    text: str
    tokens: list
    start: Pose
    path: list                     # gold poses, start first, -1 resolved
    actions: list | None           # None when the raw path is not a sequence of legal steps
    problem: str = ''              # why ``actions`` is None
    sentence_ids: list = field(default_factory=list)   # paragraphs: their sentences, in order
    raw_path: list = field(default_factory=list)       # the corpus path, before resolve_start
    lang: str = 'en'                                   # the language of ``text`` (LANGUAGES)

    @property
    def goal(self):
        """The gold final pose."""
        return self.path[-1]


def resolve_start(raw_path, policy='right'):
    """Replace an initial -1 heading by a concrete one; return the resolved list of poses."""
    if policy not in START_POLICIES:
        raise ValueError(f'unknown start policy {policy!r}; use one of {START_POLICIES}')
    path = [Pose(*p) for p in raw_path]
    if path[0].heading != -1:
        return path
    x, y, _ = path[0]
    known = next((p.heading for p in path if p.heading != -1), 0)
    if policy == 'drop' or len(path) == 1 or (policy == 'zero' and known == 0):
        return path[1:] or [Pose(x, y, known)]
    if policy == 'right':
        return [Pose(x, y, (known - 90) % 360)] + path[1:]
    between = {90: [], 180: [90], 270: []}[known]   # fewest turns from heading 0
    return [Pose(x, y, 0)] + [Pose(x, y, h) for h in between] + path[1:]


def actions_from_path(path):
    """Derive forward/left/right from consecutive poses, then ``stop``; raise on an illegal step."""
    actions = []
    for a, b in zip(path, path[1:]):
        if (a.x, a.y) == (b.x, b.y) and (b.heading - a.heading) % 360 in (90, 270):
            actions.append('right' if (b.heading - a.heading) % 360 == 90 else 'left')
        elif a.heading == b.heading and (b.x - a.x, b.y - a.y) == STEP[a.heading]:
            actions.append('forward')
        else:
            raise ValueError(f'illegal step {tuple(a)} -> {tuple(b)}')
    return actions + ['stop']


def _parse_path(text):
    return [tuple(p) for p in ast.literal_eval(text.strip())]


def make_example(id, map_name, text, raw_path, policy, sentence_ids=(), lang='en'):
    """Resolve the start of ``raw_path`` and derive the gold actions (None if a step is illegal)."""
    path = resolve_start(raw_path, policy)
    try:
        actions, problem = actions_from_path(path), ''
    except ValueError as e:
        actions, problem = None, str(e)
    return Example(id, map_name, text, language(lang).tokenize(text), path[0], path, actions, problem,
                   list(sentence_ids), list(raw_path), lang)


def _example(node, policy, sentence_ids=(), lang='en'):
    """One <example> as an Example.

    SingleSentence_Mandarin.xml keeps the English in an XML comment (the parser skips it), and
    Paragraph_Mandarin.xml writes the maps as Grid0 / Jelly0 / L0.
    """
    text = ' '.join(node.find('instruction').text.split())
    return make_example(node.get('id'), node.get('map').lower().removesuffix('0'), text,
                        _parse_path(node.find('path').text), policy, sentence_ids, lang)


def mirror(example):
    """The example in the mirror image of its map: x -> -x, and 'left' <-> 'right' in text and path.

    The resolved path is mirrored, so the copy keeps the example's start heading in mirror image
    (a first ``right`` turn becomes a first ``left``): start-heading copies stay what they are.
    """
    pattern, swap = language(example.lang).swap
    text = re.sub(pattern, lambda m: swap[m.group(1).lower()], example.text, flags=re.I)
    m = make_example(example.id, example.map + MIRROR, text, [mirror_pose(p) for p in example.path],
                     'right', example.sentence_ids, example.lang)
    return replace(m, raw_path=[mirror_pose(p) for p in example.raw_path])


def unknown_start(example):
    """True if the corpus path starts with an unknown heading (-1)."""
    return bool(example.raw_path) and example.raw_path[0][2] == -1


def with_start_heading(example, name):
    """An unknown-start example started at heading h + offset (``START_HEADINGS[name]``).

    h is the first known heading of the route; the gold path gains the turns that face h
    (``right`` from h - 90, the corpus convention; none from h; ``left`` from h + 90; two ``left``
    from h + 180). Examples with a known start heading, and every example under 'convention'
    (how ``resolve_start`` already started it), are returned unchanged.
    """
    if name == 'convention' or not unknown_start(example):
        return example
    offset = START_HEADINGS[name]
    route = resolve_start(example.raw_path, 'drop')         # starts facing h
    x, y, h = route[0]
    turns, pose = TURNS_TO_H[offset], Pose(x, y, (h + offset) % 360)
    path = [pose]
    for turn in turns:
        pose = Pose(x, y, (pose.heading + (90 if turn == 'right' else -90)) % 360)
        path.append(pose)
    path += route[1:]
    actions = None if example.actions is None else turns + actions_from_path(route)
    return replace(example, start=path[0], path=path, actions=actions)


def _root(name):
    path = data_root() / 'instructions' / 'chen_mooney' / name
    try:
        return ET.parse(path).getroot()
    except FileNotFoundError:
        raise WorldError(missing_corpus_message(path)) from None


@lru_cache(maxsize=None)
def load_single(policy='right', lang='en'):
    """Return the 3,237 single-sentence examples of ``SingleSentence.xml`` in file order."""
    return tuple(_example(node, policy, (), lang)
                 for node in _root(language(lang).files[0]).iter('example'))


@lru_cache(maxsize=None)
def load_paragraphs(policy='right', lang='en'):
    """Return the 706 paragraphs of ``Paragraph.xml``, each with its sentence ids (may be empty)."""
    by_paragraph = {}
    for s in load_single(policy, lang):
        by_paragraph.setdefault(s.id.split('-')[0], []).append(s.id)
    return tuple(_example(node, policy, by_paragraph.get(node.get('id'), []), lang)
                 for node in _root(language(lang).files[1]).iter('example'))


@lru_cache(maxsize=None)
def by_id(task, lang='en'):
    """{id: example} of the single sentences (task 'single') or the paragraphs (task 'multi')."""
    return {e.id: e for e in (load_single(lang=lang) if task == 'single' else load_paragraphs(lang=lang))}


@lru_cache(maxsize=None)
def world(name):
    """The corpus world ``name``, a generated one (``gen-<n>``), or either's mirror image (``+ MIRROR``).

    Cached.
    """
    if name.endswith(MIRROR):
        return world(name[:-len(MIRROR)]).mirrored()
    return generated.generate(name) if generated.is_generated(name) else load_world(name)


def replay(example):
    """Return '' if the gold actions, run on the map from the start, end on the gold pose."""
    if example.actions is None:
        return example.problem
    w, pose = world(example.map), example.start
    for a in example.actions:
        pose, ok = w.step(pose, a)
        if not ok:
            return f'blocked forward at {tuple(pose)}'
    return '' if pose == example.goal else f'ends at {tuple(pose)}, not {tuple(example.goal)}'

"""Which way the first turn goes: the start heading a reoriented search chose against the gold one.

A reoriented search (``beam_search.start_beam``) starts an instruction whose start heading is
unknown from its pose turned to face each of the four headings, the turns free. Definitions:

- the **chosen start heading**: the heading of the seed the chosen hypothesis set off from, the
  pose its first sentence starts at (``seed_heading``);
- the **gold start heading**: the heading the gold route faces when it first moves forward, or,
  for a route that never moves, the heading it ends facing (``first_heading``): the seed from
  which the gold route needs no turn before its first step;
- the chosen route's **first move**: ``first_heading`` of the chosen route (its seed's heading
  with the turns the sentence then takes before its first step);
- a sentence **names a landmark** if it has a word of ``landmark_words``: an item, a floor or a
  wall painting of the maps, by its name or a form of it.

``measure`` scores the validation instructions of each fold (``folds.validation``) this way.
"""
from law_nav import corpus, decoding, folds, metrics, speaker
from law_nav.checkpoint import load_policy
from law_nav.corpus import MAPS
from law_nav.folds import fold_folder
from law_nav_sim.world import FLOORS, ITEMS, WALLS


def first_heading(poses):
    """The heading of the first pose that moves forward; the last pose's heading if none does."""
    for a, b in zip(poses, poses[1:]):
        if (a.x, a.y) != (b.x, b.y):
            return a.heading
    return poses[-1].heading


def seed_heading(hypothesis):
    """The heading the hypothesis' first sentence starts from (after the free turns of its seed)."""
    return hypothesis.poses[hypothesis.starts[0]].heading


def landmark_words(vocabulary, names=ITEMS + FLOORS + WALLS):
    """The words of ``vocabulary`` that name one of ``names`` (the maps' items, floors, paintings).

    A word names ``n`` if one of its hyphen-separated parts starts with ``n`` (``n`` without a
    final 'y' for a name that has one: 'butterflies', 'pink-flowered', 'grassy', 'wooden') or is
    one half of ``n`` whose other half is also a word of ``vocabulary`` ('hat' and 'rack' of
    hatrack, 'stool' of barstool).
    """
    vocabulary = set(vocabulary)

    def names_it(part, n):
        if part.startswith(n.removesuffix('y')):
            return True
        rest = n.removeprefix(part) if n.startswith(part) else n.removesuffix(part)
        return bool(part) and rest != n and rest in vocabulary      # one half of a compound name

    return {w for w in vocabulary if any(names_it(part, n) for part in w.split('-') for n in names)}


def rows(policy, instructions, task, words, beam=10, reranker=None):
    """One row per unknown-start (corpus example, sentences) of ``instructions``, searched reoriented.

    {id, map, landmark (its first sentence has a word of ``words``), chosen, gold (the two start
    headings), moved (the chosen route's ``first_heading``), success (``metrics.success`` of ``task``)}.
    """
    todo = [(e, s) for e, s in instructions if corpus.unknown_start(e)]
    chosen = decoding.routes(policy, [(corpus.world(e.map), e.start, s) for e, s in todo], beam,
                             [True] * len(todo), reranker)
    return [{'id': e.id, 'map': e.map, 'landmark': any(t in words for t in s[0]),
             'chosen': seed_heading(h), 'gold': first_heading(e.path), 'moved': first_heading(h.poses),
             'success': metrics.success(task, e.goal, h.poses[-1])} for (e, s), h in zip(todo, chosen)]


def rate(rows, ok):
    """{n, rate, stderr} of ``ok`` over ``rows`` (the binomial standard error)."""
    p = metrics.rate(rows, ok)
    return {'n': len(rows), 'rate': p, 'stderr': metrics.stderr(p, len(rows))}


AGREES = {'seed': lambda r: r['chosen'] == r['gold'],          # the chosen start heading is the gold one
          'first_move': lambda r: r['moved'] == r['gold']}   # the chosen route's first move faces it


def table(rows):
    """Per group of ``rows`` (all, landmark, no_landmark), per ``AGREES`` test: how often it holds.

    {right, accuracy_right, accuracy_wrong}: how often the test holds, the accuracy where it holds
    and where it does not, each a ``rate``.
    """
    groups = {'all': rows, 'landmark': [r for r in rows if r['landmark']],
              'no_landmark': [r for r in rows if not r['landmark']]}
    return {name: {test: {'right': rate(g, ok),
                          'accuracy_right': rate([r for r in g if ok(r)], lambda r: r['success']),
                          'accuracy_wrong': rate([r for r in g if not ok(r)], lambda r: r['success'])}
                   for test, ok in AGREES.items()}
            for name, g in groups.items()}


def measure(models, task='single', beam=10, speakers=None, words=None):
    """``table`` of the unknown-start validation instructions of every fold of ``models``, reoriented.

    ``speakers``: rerank with the speakers in that folder at their stored weights ('auto').
    ``words``: the landmark words (default: ``landmark_words`` of the single sentences' words).
    """
    words = words or landmark_words(t for e in corpus.load_single() for t in e.tokens)
    found = []
    for name in MAPS:
        policy = load_policy(fold_folder(models, name))
        reranker = None if speakers is None else decoding.load_reranker(
            fold_folder(speakers, name, speaker.FILES), 'auto', policy.meta)
        found += rows(policy, folds.validation(policy.meta, task), task, words, beam, reranker)
    return table(found)

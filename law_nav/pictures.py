"""What the pictures show: corpus examples, any instruction, recorded bags and training logs.

This module decodes (``law_nav.alignment``) or reads (``law_nav.score`` for bags, ``train.jsonl``
logs) and hands the result to ``law_nav.draw``; ``law-nav draw``, ``law-nav explain`` and
``law-nav report`` call it.
"""
import json
from dataclasses import dataclass, field
from pathlib import Path

from law_nav import ablations, alignment, corpus, draw, folds, metrics, score
from law_nav.checkpoint import load_policy
from law_nav.corpus import MAPS
from law_nav_sim.world import Pose, WorldError, load_world, say_pose

CATEGORIES = ('success', 'near miss', 'failure')
EXAMPLE_MODELS = 'models/vdev'         # held-out folds: every map decoded by models that never saw it
INSTRUCTION_MODELS = 'models/default'  # the planner's models


class PictureError(ValueError):
    """An example, episode or pose that cannot be drawn."""


@dataclass
class Decoded:
    """A route to draw: its world, the panels (gold and predicted), its sentences and a title."""

    world: object
    panels: list
    segments: list = field(default_factory=list)
    title: str = ''
    text: str = ''
    category: str = ''         # success | near miss | failure ('' without a goal)
    ident: str = ''            # the corpus example's id, if it is one


def verdict(task, world, goal, final):
    """(category, words): success, near miss (at most one hall away) or failure, said in words."""
    if metrics.success(task, goal, final):
        return 'success', 'success: the route ends ' + ('on the goal pose' if task == 'single' else
                                                         'in the goal cell')
    hops = world.hops(final, goal)
    if hops == 0:
        return 'near miss', 'near miss: the goal cell, facing the wrong way'
    return ('near miss' if hops == 1 else 'failure'), \
        f'{"near miss" if hops == 1 else "failure"}: {hops} hall{"s" if hops != 1 else ""} from the goal'


def find_example(ident, start=None, lang='en', maps=MAPS):
    """(example, sentence token lists, task) of a corpus id: '12-3' is a sentence, '12' a paragraph.

    A paragraph starts as ``law-nav evaluate --start`` says (``start``; None: evaluate's default).
    """
    task = 'single' if '-' in str(ident) else 'multi'
    for name in maps:
        for e, sentences in folds.examples_of(task, name, start or folds.STARTS[0], lang=lang):
            if e.id == str(ident):
                return e, sentences, task
    raise PictureError(f'no corpus example {ident!r}: use a sentence id of SingleSentence.xml ("12-3") '
                       'or a paragraph id of Paragraph.xml ("12") that has sentences')


def label(decode, beam):
    """'beam 10' or 'greedy'."""
    return f'beam {beam}' if decode == 'beam' else 'greedy'


def decode_example(models, ident, decode='beam', beam=10, start=None, policy=None):
    """Decode corpus example ``ident`` with the models for its map (``folds.fold_folder``)."""
    e, _, _ = find_example(ident, start)      # the translations share ids, maps and paths
    policy = policy or load_policy(folds.fold_folder(models, e.map))
    e, sentences, task = find_example(ident, start, policy.lang, [e.map])
    world = corpus.world(e.map)
    segments = alignment.route(policy, world, e.start, sentences, decode, beam)
    poses = alignment.poses_of(segments)
    category, words = verdict(task, world, e.goal, poses[-1])
    kind = f'sentence {e.id}' if task == 'single' else f'paragraph {e.id} ({len(sentences)} sentences)'
    return Decoded(world, [draw.Panel('gold route (corpus)', e.path, e.goal, moves=gold_moves(e)),
                           draw.Panel(f'predicted route ({label(decode, beam)})', poses, e.goal,
                                      moves=segment_moves(segments))],
                   segments, f'{kind} on map {e.map}: {words}', e.text, category, e.id)


def gold_moves(example):
    """The gold moves in words ('' if the corpus path is not a sequence of legal steps)."""
    return 'moves: ' + draw.say_moves(example.actions[:-1]) if example.actions else ''


def segment_moves(segments):
    """The moves sentence by sentence: '1: right | 2: forward x2'."""
    if len(segments) == 1:
        return 'moves: ' + draw.say_moves(segments[0].moves)
    return 'moves by sentence: ' + ' | '.join(f'{i}: {draw.say_moves(s.moves)}'
                                              for i, s in enumerate(segments, 1))


def decode_instruction(models, world_name, start, text, decode='beam', beam=10):
    """Decode any instruction ``text`` on ``world_name`` from ``start`` (x, y, heading)."""
    world = load_world(world_name)
    pose = world.check_pose(Pose(*start))
    name = world_name if world_name in MAPS else ''
    policy = load_policy(folds.fold_folder(models, name) if name else models)
    lang = corpus.language(policy.lang)
    sentences = lang.split_sentences(text)
    if not any(lang.tokenize(s) for s in sentences):
        raise PictureError('the instruction has no words to follow')
    segments = alignment.route(policy, world, pose, sentences, decode, beam)
    poses = alignment.poses_of(segments)
    title = f'{len(sentences)} sentence{"s" if len(sentences) != 1 else ""} on world {world_name} from ' \
            f'{say_pose(*pose)}'
    return Decoded(world, [draw.Panel(f'predicted route ({label(decode, beam)})', poses,
                                      moves=segment_moves(segments))], segments, title, text)


def add_route_options(parser):
    """The options of ``law-nav draw`` and ``law-nav explain`` that say what to decode."""
    what = parser.add_mutually_exclusive_group()
    what.add_argument('--example', help='corpus example id: "12-3" (a sentence) or "12" (a paragraph); '
                                         'default: none')
    what.add_argument('--instruction', help='instruction text to follow on --world from --start '
                                             '(default: none)')
    parser.add_argument('--world', default='demo', help='world for --instruction (or alone, to draw it): '
                                                        'grid, jelly, l, demo or a map file '
                                                        '(default: %(default)s)')
    parser.add_argument('--start', nargs=3, type=int, metavar=('X', 'Y', 'H'), default=(0, 0, 90),
                        help='start pose for --instruction (default: 0 0 90)')
    parser.add_argument('--models', help='model folder: member-*.pt files, or one folder per held-out '
                                         f'map (default: {EXAMPLE_MODELS} for --example, '
                                         f'{INSTRUCTION_MODELS} for --instruction)')
    parser.add_argument('--decode', choices=('greedy', 'beam'), default='beam',
                        help='decoder (default: %(default)s)')
    parser.add_argument('--beam', type=int, default=10, help='beam width (default: %(default)s)')
    parser.add_argument('--out', required=True, help='PNG file to write')


def decode_options(args):
    """Decode what ``add_route_options``' options ask for."""
    if args.example:
        return decode_example(args.models or EXAMPLE_MODELS, args.example, args.decode, args.beam)
    return decode_instruction(args.models or INSTRUCTION_MODELS, args.world, args.start,
                              args.instruction, args.decode, args.beam)


def route_picture(d):
    """Figure 2: the gold and predicted routes side by side."""
    return draw.route_figure(d.world, d.panels, d.title, d.text)


def attention_picture(d):
    """Figure 3: one heat map per sentence."""
    return draw.attention_figure(d.segments, d.title)


def explain_picture(d):
    """Route and heat maps in one picture."""
    return draw.explain_figure(d.world, d.panels, d.segments, d.title, d.text)


def _pose(d):
    return Pose(d['x'], d['y'], d['heading'])


def bag_routes(path, episode=None):
    """[(episode number, (world, panels, title, text))] of a bag's episodes, for ``draw.save_routes``.

    Every episode, or only the ``episode``-th (1 = first).

    The bag is read by ``law-nav score``'s reader; the gold route comes from the corpus when it is here.
    """
    found = score.episodes(path)
    if not found:
        raise PictureError(f'{path}: no /episode messages (was it recorded by law-nav record?)')
    numbers = range(1, len(found) + 1)
    if episode is not None:
        if not 1 <= episode <= len(found):
            raise PictureError(f'{path} has episodes 1 to {len(found)}, not {episode}')
        numbers = [episode]
    return [(n, _episode_panels(path, found[n - 1], n, len(found))) for n in numbers]


def _episode_panels(path, ep, n, total):
    world = corpus.world(ep['map']) if ep['map'] in MAPS else load_world(ep['map'])
    goal = _pose(ep['goal']) if ep.get('goal') else None
    out = ep.get('outcome') or {}
    poses = [_pose(p) for p in out.get('poses') or []]
    panels = []
    try:
        gold, _, _ = find_example(ep['id'], ep.get('paragraph_start'))
        panels.append(draw.Panel('gold route (corpus)', gold.path, goal, moves=gold_moves(gold)))
    except (PictureError, WorldError, KeyError):   # no corpus here, or not a corpus example
        pass
    status = out.get('status', 'no outcome recorded')
    panels.append(draw.Panel(f'recorded route ({status})', poses, goal,
                             moves='moves: ' + draw.say_moves(out.get('actions') or [])))
    words = ''
    if poses and goal is not None and ep.get('task') in metrics.TASKS:
        words = ': ' + verdict(ep['task'], world, goal, poses[-1])[1]
    title = f'{Path(path).name}, episode {n} of {total}: {ep.get("task", "")} example {ep.get("id")} on ' \
            f'{ep["map"]}{words}'
    return world, panels, title, ' '.join(ep.get('sentences') or [])


def training_logs(folder):
    """{fold: train.jsonl records} of ``folder``'s folds (or of ``folder`` itself), in map order."""
    folder = Path(folder)
    if (folder / 'train.jsonl').exists():
        return {folder.name: _log(folder / 'train.jsonl')}
    names = sorted((p.parent.name for p in folder.glob('*/train.jsonl')),
                   key=lambda n: (MAPS.index(n) if n in MAPS else len(MAPS), n))
    return {n: _log(folder / n / 'train.jsonl') for n in names}


def _log(path):
    return [json.loads(line) for line in open(path) if line.strip()]


def learning_curves(folder, title=''):
    """The learning curves of ``folder``'s training logs, or None without logs."""
    logs = {n: rows for n, rows in training_logs(folder).items() if rows}
    return draw.learning_curves_figure(logs, title) if logs else None


def pick_examples(models, maps=MAPS, per_map=40, max_sentences=3, max_words=40, decode='beam', beam=10):
    """The first short paragraph of each category (success, near miss, failure), map by map.

    Looks at most ``per_map`` paragraphs of each map; returns {category: Decoded} (some may lack).
    """
    found = {}
    for name in maps:
        policy = load_policy(folds.fold_folder(models, name))
        candidates = [e for e, s in folds.examples_of('multi', name)
                      if 2 <= len(s) <= max_sentences and len(e.tokens) <= max_words][:per_map]
        for e in candidates:
            d = decode_example(models, e.id, decode, beam, policy=policy)
            found.setdefault(d.category, d)
            if len(found) == len(CATEGORIES):
                return {c: found[c] for c in CATEGORIES}
    return {c: found[c] for c in CATEGORIES if c in found}


def report_figures(models, out_dir, prefix='figures', per_map=40, progress=print):
    """Draw the report's figures into ``out_dir``; return [{heading, caption, file}].

    ``file`` is ``prefix``/name, as RESULTS.md links it.
    Figure 2: the first short vDev paragraph that succeeds, one that nearly does and one that fails;
    Figure 3: the heat maps of the success; learning curves of every model folder with logs.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = []

    def add(fig, name, heading, caption):
        w, h = draw.save(fig, out_dir / name)
        progress(f'figure {out_dir / name} ({w} x {h} px)')
        figures.append({'heading': heading, 'caption': caption, 'file': f'{prefix}/{name}'})

    vdev = Path(models) / 'vdev'
    if all(any((vdev / m).glob('member-*.pt')) for m in MAPS):
        picked = pick_examples(vdev, per_map=per_map)
        for category, d in picked.items():
            add(route_picture(d), f'route-{category.replace(" ", "-")}.png', f'Figure 2 ({category}).',
                f'Paragraph {d.ident}, decoded by the vDev ensemble that never saw its map (beam 10, '
                f'started as `law-nav evaluate --start {folds.STARTS[0]}` starts it): the gold route of '
                'the corpus (left) and the predicted one (right), the goal ringed. '
                f'{d.title.split(": ", 1)[1].capitalize()}.')
        shown = picked.get('success') or next(iter(picked.values()), None)
        if shown is not None:
            add(attention_picture(shown), f'attention-{shown.ident}.png', 'Figure 3.',
                f'Alignment heat maps of paragraph {shown.ident} (the Figure 2 {shown.category}): for each '
                'sentence, its words (x) by the decisions the model took (y, labelled with the action), '
                'coloured by the ensemble\'s mean attention weight on each word at that decision.')
    folders = [('vdev', vdev), ('vtest', Path(models) / 'vtest'), ('default', Path(models) / 'default')]
    folders += [(f'{ablations.FOLDER}/{a.key}', ablations.folder(models, a)) for a in ablations.ABLATIONS[1:]]
    explained = False
    for name, folder in folders:
        fig = learning_curves(folder, f'models/{name}') if folder.is_dir() else None
        if fig is not None:
            add(fig, f'learning-curves-{name.replace("/", "-")}.png', f'Learning curves, models/{name}.',
                'As above, from its train.jsonl.' if explained else
                'Per fold: the training loss (top: each member\'s when the log has it, and their mean in '
                'black) and the selection-set accuracy (bottom: one line per member, the dot at the epoch '
                'the member keeps, their mean in black) after each epoch, from the committed train.jsonl.')
            explained = True
    return figures

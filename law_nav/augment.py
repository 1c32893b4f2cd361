"""Speaker-driven data augmentation (the speaker-follower idea, Fried et al., NeurIPS 2018).

Routes are sampled on the training maps of a fold and their mirror images (``sample_routes``), or
on generated SAIL-like worlds (``law_nav_sim.generated``, ``gen-<n>``) and their mirror images,
described by the fold's speaker (``speaker.generate``) and written as JSON lines, one synthetic
example each: ``{"map", "start": [x, y, heading], "tokens", "actions"}`` (actions end in ``stop``).
``law-nav train --synthetic FILE`` adds them to the training set, never to validation
(``read_synthetic``).

A route copies the shape of a random training route of the fold (its runs of turns and of forward
moves, in order): each run of turns turns the same number of times, left or right at random, each
run of forward moves goes as many halls forward. It starts at a random node and heading of that
route's map (or, with even odds, its mirror image); a draw that would walk into a wall (the
world's own rule, ``World.step``) is drawn again from another start.
"""
import json
import random
from itertools import groupby
from pathlib import Path

import torch

from law_nav import corpus, folds, speaker
from law_nav.batch import Table
from law_nav_sim.generated import PREFIX, is_generated
from law_nav_sim.world import HEADINGS, MIRROR, Pose

TRIES = 200   # starts tried for one route shape before another shape is drawn


def shape(actions):
    """The runs of a route's actions before ``stop``: [('turn' | 'forward', length), ...]."""
    kinds = ('forward' if a == 'forward' else 'turn' for a in actions if a != 'stop')
    return [(k, len(list(run))) for k, run in groupby(kinds)]


def walk(world, start, runs, rng):
    """The actions of ``runs`` walked from ``start`` (turns left or right at random), or None at a wall."""
    pose, actions = start, []
    for kind, n in runs:
        steps = ['forward'] * n if kind == 'forward' else [rng.choice(('left', 'right'))] * n
        for a in steps:
            pose, ok = world.step(pose, a)
            if not ok:
                return None
            actions.append(a)
    return actions + ['stop']


def sample_routes(examples, count, rng, mirror=True, worlds=None):
    """``count`` routes (map name, start Pose, actions) shaped like random routes of ``examples``.

    Each on the map of the route it copies, or on one of the ``worlds`` (names) drawn at random.
    """
    templates = [e for e in examples if e.actions is not None and not e.map.endswith(MIRROR)]
    if not templates:
        raise ValueError('no training routes to copy the shape of')
    out = []
    while len(out) < count:
        e = rng.choice(templates)
        name = rng.choice(worlds) if worlds else e.map
        name = name + MIRROR if mirror and rng.random() < 0.5 else name
        world, runs = corpus.world(name), shape(e.actions)
        cells = sorted(world.items)
        for _ in range(TRIES):
            start = Pose(*rng.choice(cells), rng.choice(HEADINGS))
            actions = walk(world, start, runs, rng)
            if actions is not None:
                out.append((name, start, actions))
                break
    return out


def path_of(name, start, actions):
    """The poses of ``actions`` walked from ``start`` on map ``name`` (start first, one per action)."""
    world, path = corpus.world(name), [Pose(*start)]
    for a in actions[:-1]:
        pose, ok = world.step(path[-1], a)
        if not ok:
            raise ValueError(f'{a} from {tuple(path[-1])} walks into a wall of map {name}')
        path.append(pose)
    return path


def training_maps(protocol, held_out, seed=0):
    """The maps (and their mirror images) the follower of this fold trains on."""
    train_set, _ = folds.fold_data(protocol, held_out, seed)
    names = sorted({e.map for e in train_set})
    return names + [n + MIRROR for n in names]


def synthesize(speaker_dir, protocol, held_out, count, seed=0, sample=False, mirror=True, generated=0):
    """``count`` synthetic examples (dicts) of the fold: sampled routes described by its speaker.

    The speaker must belong to the fold (its files say protocol and held-out map); the routes copy
    the shapes of the training routes of the speaker's own split. ``generated``: walk them on the
    generated worlds ``gen-0`` ... ``gen-<generated - 1>`` instead of the fold's training maps.
    """
    model, vocab, meta = speaker.load(speaker_dir)
    if (meta.get('protocol'), meta.get('held_out')) != (protocol, held_out):
        raise ValueError(f'{speaker_dir}: the speaker of fold {meta.get("protocol")}/'
                         f'{meta.get("held_out")}, not of {protocol}/{held_out}')
    rng = random.Random(seed)
    options = meta.get('options', {})
    train_set, _ = folds.fold_data(protocol, held_out, options.get('seed', 0),
                                   validation_split=options.get('validation_split', 'paragraphs'))
    worlds = [f'{PREFIX}{n}' for n in range(generated)]
    routes = sample_routes(train_set, count, rng, mirror, worlds)
    table = Table(sorted({name for name, _, _ in routes}))
    spoken = [([table.index(name, p) for p in path_of(name, start, actions)], actions)
              for name, start, actions in routes]
    words = speaker.generate(model, vocab, table.features, spoken, sample=sample,
                             generator=torch.Generator().manual_seed(seed))
    return [{'map': name, 'start': list(start), 'tokens': tokens, 'actions': actions,
             'speaker_logp': round(logp, 4)}
            for (name, start, actions), (tokens, logp) in zip(routes, words)]


def write(path, records):
    """Write ``records`` as JSON lines."""
    Path(path).write_text(''.join(json.dumps(r) + '\n' for r in records))


def read_synthetic(path, maps):
    """The synthetic examples of ``path`` as corpus Examples; ValueError for a map not in ``maps``.

    A generated world (``gen-<n>`` or its mirror image) is no map of the corpus: always allowed.
    Each route is replayed on its map: a step into a wall is an error, not a training example.
    """
    out = []
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        try:
            r = json.loads(line)
            if r['map'] not in maps and not is_generated(str(r['map']).removesuffix(MIRROR)):
                raise ValueError(f'map {r["map"]!r} is not a training map of this fold ({", ".join(maps)})')
            tokens, actions = [str(t) for t in r['tokens']], list(r['actions'])
            if not actions or actions[-1] != 'stop' or 'stop' in actions[:-1]:
                raise ValueError('the actions must end with one stop')
            route = path_of(r['map'], corpus.world(r['map']).check_pose(r['start']), actions)
        except (ValueError, KeyError, TypeError) as e:
            raise ValueError(f'{path} line {n}: {e}') from None
        out.append(corpus.Example(f'synthetic-{n}', r['map'], ' '.join(tokens), tokens, route[0],
                                  route, actions))
    return out

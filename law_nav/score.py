"""``law-nav score BAG``: accuracy, the distance table and per-example results from a bag alone.

Reads the bag's ``/episode`` and ``/outcome`` messages (``msg_docs/bag.md``). An episode is
finished when the outcome of its instruction (``instruction_id``) has status ``stopped`` or
``max_steps``, the two ways ``law-nav evaluate``'s decoders end; its final pose is the outcome's.
Each example counts once (its first finished episode). Scoring is ``law_nav.metrics``, as in
``law-nav evaluate``, and ``--json`` prints the same keys as ``law-nav evaluate --json`` (its
``seconds`` is the recording's duration; ``members`` is null: the planner uses whole ensembles).
"""
import json

from law_nav import bag, corpus, metrics
from law_nav.wire import FINISHED
from law_nav_sim.world import Pose


def as_pose(d):
    """A pose dict {x, y, heading} as a Pose."""
    return Pose(d['x'], d['y'], d['heading'])


def episodes(path):
    """The bag's episodes in order: each ``/episode`` message (a dict) with its ``outcome`` or None.

    A latched ``/episode`` recorded twice (a recorder joining late) counts once.
    """
    found = {}
    for topic, _, msg in bag.messages(path, ('/episode', '/outcome')):
        try:
            data = json.loads(msg.data)
        except ValueError:
            continue
        if not isinstance(data, dict):
            continue
        if topic == '/episode':
            if problem := episode_problem(data):
                raise bag.BagError(f'{path}: an /episode message is malformed: {problem}')
            found.setdefault(data['instruction_id'], {**data, 'outcome': None})
        elif (e := found.get(data.get('id'))) is not None and e['outcome'] is None:
            if problem := outcome_problem(data):
                raise bag.BagError(f'{path}: the /outcome of {data["id"]} is malformed: {problem}')
            e['outcome'] = data
    return list(found.values())


def is_pose(d):
    """Whether ``d`` is a pose dict {x, y, heading} of integers."""
    return isinstance(d, dict) and all(type(d.get(k)) is int for k in ('x', 'y', 'heading'))


def episode_problem(data, keys=('instruction_id', 'id')):
    """What an /episode dict lacks ('' if nothing; msg_docs/episode.md).

    It needs the string ``keys`` and, to be scored (``map`` among them), a ``goal`` pose.
    """
    for key in keys:
        if not isinstance(data.get(key), str):
            return f'"{key}" must be a string'
    if 'map' in keys and not is_pose(data.get('goal')):
        return '"goal" must be a pose {x, y, heading} of integers'
    return ''


def outcome_problem(data):
    """What an /outcome dict lacks for scoring ('' if nothing): msg_docs/outcome.md."""
    if not isinstance(data.get('status'), str):
        return '"status" must be a string'
    if not isinstance(data.get('actions'), list):
        return '"actions" must be a list'
    if data.get('final_pose') is not None and not is_pose(data['final_pose']):
        return '"final_pose" must be a pose {x, y, heading} of integers or null'
    return ''


def finished(episodes):
    """{example id: episode} of the finished episodes, the first one of each example."""
    done = {}
    for e in episodes:
        if e['outcome'] and e['outcome']['status'] in FINISHED and e['outcome']['final_pose']:
            done.setdefault(e['id'], e)
    return done


def score(path):
    """Return (report with ``law-nav evaluate --json``'s keys, per-example rows, unfinished ids)."""
    found = episodes(path)
    done = finished(found)
    for e in done.values():
        if problem := episode_problem(e, ('instruction_id', 'id', 'map', 'task')):
            raise bag.BagError(f'{path}: the /episode of {e["instruction_id"]} is malformed: {problem}')
    tasks = {e['task'] for e in done.values()}
    if len(tasks) > 1:
        raise bag.BagError(f'{path} mixes tasks {sorted(tasks)}; score one task per bag')
    rows = []
    for e in done.values():
        final = as_pose(e['outcome']['final_pose'])
        lang = e.get('lang', 'en')
        words = corpus.language(lang).tokenize(e['sentences'][0]) if e.get('sentences') else []
        row = metrics.result(e['task'], e['id'], e['map'], as_pose(e['goal']), final,
                             corpus.by_id(e['task'], lang)[e['id']], words, lang)
        rows.append({**row, 'task': e['task'], 'status': e['outcome']['status'],
                     'actions': e['outcome']['actions'], 'final_pose': list(final)})
    first = next(iter(done.values()), {})
    info = bag.read_metadata(path)
    report = {**metrics.summarize(rows), 'task': first.get('task'), 'decode': first.get('decode'),
              'beam': first.get('beam'), 'members': None, 'models': first.get('models'),
              'start': first.get('paragraph_start'), 'heading': first.get('heading', 'convention'),
              'segmentation': 'gold' if first.get('task') == 'multi' else None,
              'lang': first.get('lang', 'en') if first else None,
              'split': 'test', 'reorient': first.get('reorient', 'off'),
              'seconds': info['duration']['nanoseconds'] / 1e9,
              **({'speaker': {'speakers': first['speaker'], 'weight': first.get('speaker_weight')}}
                 if first.get('speaker') else {})}
    unfinished = list(dict.fromkeys(e['id'] for e in found if e['id'] not in done))
    return report, rows, unfinished

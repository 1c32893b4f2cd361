"""Property-based tests (hypothesis) of everything that parses outside input.

Instruction text and JSON, observation JSON, action words, world files, model (checkpoint) files
and bag files: random, truncated and mutated inputs give a clear error of the documented kind
(or a valid result), never another exception or a hang. Every instruction gets one outcome.
"""
import json
import queue
import shutil
import tempfile
from pathlib import Path

import pytest
import torch
from helpers import bags
from helpers.models import walker
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from law_nav import bag, score
from law_nav.checkpoint import load_member, load_policy
from law_nav.features import featurize
from law_nav.model_files import ModelError
from law_nav.planner.jobs import parse_instruction
from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner
from law_nav.wire import AUTO_ID
from law_nav_sim.episode import Episodes, observation_problem
from law_nav_sim.world import ACTIONS, DEMO_WORLD, WorldError, load_world

QUICK = settings(max_examples=150, deadline=None, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FILES = settings(QUICK, max_examples=60)
STATUSES = {'stopped', 'max_steps', 'timeout', 'rejected', 'preempted'}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12)
instruction_objects = st.dictionaries(
    st.sampled_from(['id', 'text', 'sentences', 'min_seq', 'other']),
    json_values | st.text(max_size=40) | st.lists(st.text(max_size=20), max_size=4), max_size=5)
terminal_text = st.lists(st.sampled_from(['go', 'forward', ' ', '.', '\n', '\x1b[0m', '\x1b[2J',
                                          '\x1b]0;t\x07', '\x1b', '\x9b', '\x1b[1;31m', '\x07',
                                          '\x1bc', '[', '{', '"', '\x00']), max_size=12).map(''.join)
instruction_data = st.text(max_size=60) | terminal_text | instruction_objects.map(json.dumps) | \
    instruction_objects.map(json.dumps).flatmap(lambda s: st.integers(0, len(s)).map(lambda n: s[:n]))


@given(instruction_data)
@QUICK
def test_any_instruction_data_parses_to_a_job_or_a_reason(data):
    job, problem = parse_instruction(data)
    assert isinstance(problem, str) and all(isinstance(s, str) for s in job.sentences)
    assert not any(c in s for s in job.sentences for c in '\x1b\x9b')   # escapes are gone
    if not problem and data.lstrip().startswith(('{', '[')):
        assert isinstance(json.loads(data), dict)
    if problem.startswith('not valid JSON'):
        with pytest.raises(ValueError):
            json.loads(data)


class InProcess:
    """A walker Planner wired straight to an Episodes sim (each action answered at once)."""

    def __init__(self):
        self.sim, self.outcomes, self.logged = Episodes(), queue.Queue(), []
        self.planner = Planner(load_policy(walker()), Settings(decode='greedy', observation_timeout=5.0),
                               lambda a: self.planner.observe(self.sim.act(a)[0]),
                               self.outcomes.put, log=self.logged.append)
        self.planner.observe(self.sim.reset('demo', [0, 0, 90]))


@pytest.fixture(scope='module')
def loop():
    lp = InProcess()
    yield lp
    lp.planner.close()


@given(data=instruction_data)
@QUICK
def test_every_instruction_gets_exactly_one_outcome(loop, data):
    ident = loop.planner.instruct(data)
    out = loop.outcomes.get(timeout=30)
    assert out['id'] == ident and out['status'] in STATUSES and isinstance(out['reason'], str)
    assert loop.outcomes.empty()
    if data.strip() and not data.lstrip().startswith(('{', '[')):
        assert ident.startswith(AUTO_ID)


def valid_observation():
    sim = Episodes()
    sim.reset('demo', [0, 0, 90])
    return sim.act('forward')[0]


def mutations(observation):
    """A valid observation with one key dropped, retyped, or a nested part replaced."""
    def drop(key):
        return {k: v for k, v in observation.items() if k != key}

    def put(key, value):
        return {**observation, key: value}

    def nested(direction, value):
        return {**observation, 'view': {**observation['view'], direction: value}}
    keys = st.sampled_from(sorted(observation))
    return (keys.map(drop) | st.tuples(keys, json_values).map(lambda kv: put(*kv))
            | st.tuples(st.sampled_from(['item', 'forward', 'left', 'right', 'behind']), json_values)
            .map(lambda dv: nested(*dv)) | json_values)


@given(mutations(valid_observation()))
@QUICK
def test_observation_checks_accept_exactly_what_the_planner_can_use(message):
    problem = observation_problem(message)
    assert isinstance(problem, str)
    if not problem:   # usable: the features and the pose can be computed
        assert len(featurize(message['view'])) == 78
        assert set(message['pose']) >= {'x', 'y', 'heading'}


@given(st.lists(mutations(valid_observation()), max_size=5))
@FILES
def test_malformed_observations_are_logged_and_the_planner_goes_on(loop, messages):
    before = len(loop.logged)
    for m in messages:
        loop.planner.observe(m)
    assert len(loop.logged) - before == sum(1 for m in messages if observation_problem(m))
    loop.planner.observe(loop.sim.reset('demo', [0, 0, 90]))
    loop.planner.instruct('go forward')
    out = loop.outcomes.get(timeout=30)
    assert (out['status'], out['final_pose']) == ('stopped', {'x': 3, 'y': 0, 'heading': 90})


def test_a_truncated_observation_is_not_json():
    text = json.dumps(valid_observation())
    for n in range(0, len(text), 7):
        with pytest.raises(ValueError):
            json.loads(text[:n])   # what the node catches and logs before the planner sees it


@given(st.text(max_size=50) | st.tuples(st.sampled_from(ACTIONS), st.sampled_from([' ', '\n', '\x00', 'S']))
       .map(''.join))
@QUICK
def test_any_action_data_is_executed_only_if_it_is_an_action_word(data):
    sim = Episodes()
    before = sim.reset('demo', [0, 0, 90])
    obs, _ = sim.act(data)
    assert obs['seq'] == before['seq'] + 1 and not observation_problem(obs)
    assert (obs['result'] == 'rejected') == (data not in ACTIONS)
    assert len(obs['error']) < len(repr(data[:40])) + 150   # quotes at most 40 characters


DEMO_TEXT = DEMO_WORLD.read_text()


def edited_world_texts():
    """The demo world truncated, with a slice cut out, or with an attribute value replaced."""
    n = len(DEMO_TEXT)
    cut = st.integers(0, n).map(lambda i: DEMO_TEXT[:i])
    hole = st.tuples(st.integers(0, n), st.integers(1, 40)).map(
        lambda a: DEMO_TEXT[:a[0]] + DEMO_TEXT[a[0] + a[1]:])
    values = st.sampled_from(['x', 'y', 'item', 'floor', 'wall', 'node1', 'node2'])
    retyped = st.tuples(values, st.text(max_size=6).filter(lambda t: '"' not in t and '<' not in t
                                                            and '&' not in t)).map(
        lambda kv: DEMO_TEXT.replace(f'{kv[0]}="', f'{kv[0]}="{kv[1]}', 1))
    return cut | hole | retyped | st.binary(max_size=200).map(lambda b: b.decode('latin-1'))


def loaded_or_refused(load, name, content, error):
    """``load(path)`` of a temporary file ``name`` holding ``content`` (text or bytes): what it
    returns, or None if it raised ``error``, whose message must name the file."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding='utf-8', errors='surrogatepass')
        try:
            return load(path)
        except error as e:
            assert str(path) in str(e)
            return None


@given(edited_world_texts())
@FILES
def test_any_world_file_loads_or_is_a_world_error(text):
    world = loaded_or_refused(lambda path: load_world(str(path)), 'map.xml', text, WorldError)
    if world is None:
        return
    for cell, item in world.items.items():   # what loaded is a usable world
        assert all(isinstance(v, int) for v in cell) and isinstance(item, str)
    for pair in world.halls:
        assert all(c in world.items for c in pair)


@pytest.mark.parametrize('edit, why', [
    (('wall="fish"', 'wall="dolphin"'), "unknown edge (0, 0)-(1, 0): wall painting 'dolphin'"),
    (('floor="blue"', 'floor="marble"'), "unknown edge (0, 0)-(1, 0): floor 'marble'"),
    (('item="sofa"', 'item="piano"'), "unknown node (0, 0): item 'piano'"),
    (('<node x="0" y="0"', '<node x="0" y="0" item=""/><node x="0" y="0"'), 'node (0, 0) is given twice'),
    (('</nodes>', '</nodes><edges><edge node1="3,2" node2="4,2" wall="fish" floor="blue"/></edges>'),
     'edge (3, 2)-(4, 2) is dangling: (4, 2) is not a node of the map'),
    (('node1="0,0" node2="1,0"', 'node1="0,0" node2="2,0"'), 'does not join two neighbouring nodes'),
    (('<node x="0"', '<node x="zero"'), "node 1: x must be an integer, not 'zero'"),
    (('node1="0,0"', 'node1="0;0"'), 'edge 1: node1 must be "x,y"'),
])
def test_malformed_world_files_get_a_clear_error(tmp_path, edit, why):
    assert edit[0] in DEMO_TEXT
    path = tmp_path / 'map.xml'
    path.write_text(DEMO_TEXT.replace(*edit, 1))
    with pytest.raises(WorldError) as e:
        load_world(str(path))
    assert why in str(e.value) and str(path) in str(e.value)


def test_an_edge_given_twice_is_refused(tmp_path):
    edge = '<edge node1="1,0" node2="0,0" wall="fish" floor="blue"/>'
    path = tmp_path / 'map.xml'
    path.write_text(DEMO_TEXT.replace('</edges>', edge + '</edges>'))
    with pytest.raises(WorldError, match=r'edge \(1, 0\)-\(0, 0\) is given twice'):
        load_world(str(path))


MEMBER = (walker() / 'member-00.pt').read_bytes()


@given(st.one_of(st.integers(0, len(MEMBER) - 1).map(lambda n: MEMBER[:n]),
                 st.lists(st.tuples(st.integers(0, len(MEMBER) - 1), st.integers(0, 255)), min_size=1,
                          max_size=8).map(lambda flips: bytes(_flip(MEMBER, flips))),
                 st.binary(max_size=300)))
@FILES
def test_any_damaged_model_file_is_a_model_error(blob):
    loaded = loaded_or_refused(load_member, 'member-00.pt', blob, ModelError)
    if loaded is None:
        return
    config, words, state, _ = loaded
    assert len(words) == config.vocab_size - 2 and all(torch.isfinite(v).all() for v in state.values())


def _flip(data, flips):
    data = bytearray(data)
    for i, b in flips:
        data[i] = b
    return data


def _saved_blob():
    return torch.load(walker() / 'member-00.pt', weights_only=True)


def _bigger_vocab(b):
    b['vocab'] = b['vocab'] + ['extra']


def _wrong_shape(b):
    b['state']['L0.bias'] = torch.zeros(1, 1, 5).half()


def _nan(b):
    b['state']['L0.bias'] = torch.full((1, 1, 4), float('nan')).half()


def _huge(b):
    b['config']['hidden'] = 90_000


def _missing_weight(b):
    del b['state']['embed']


def _unknown_switch(b):
    b['config']['aligner'] = 'psychic'


def _duplicate_words(b):
    b['vocab'] = [b['vocab'][0]] * len(b['vocab'])


@pytest.mark.parametrize('damage, why', [
    (_bigger_vocab, 'the vocabulary has 11 words (11 distinct), the config vocab_size 12 needs 10'),
    (_duplicate_words, '(1 distinct)'),
    (_wrong_shape, 'L0.bias has shape (1, 1, 5), the config needs (1, 1, 4)'),
    (_nan, 'L0.bias is not finite'),
    (_huge, 'malformed config: sizes for about'),
    (_missing_weight, "missing ['embed']"),
    (_unknown_switch, "unknown aligner 'psychic'"),
])
def test_model_files_are_checked_against_their_config(tmp_path, damage, why):
    blob = _saved_blob()
    damage(blob)
    torch.save(blob, tmp_path / 'member-00.pt')
    with pytest.raises(ModelError) as e:
        load_policy(tmp_path)
    assert why in str(e.value) and 'member-00.pt' in str(e.value)


EPISODE = bags.episode('2-1')
OUTCOME = bags.outcome(EPISODE, 'stopped')


def small_bag(path, storage, episode=EPISODE, outcome=OUTCOME):
    return bags.write_bag(path, [('/episode', episode), ('/outcome', outcome)], storage)


@pytest.fixture(scope='module')
def bag_copies():
    folder = Path(tempfile.mkdtemp(prefix='law_nav_bags_'))
    made = {s: small_bag(folder / s, s) for s in bag.STORAGES}
    yield made
    shutil.rmtree(folder)


def test_the_small_bags_score():
    with tempfile.TemporaryDirectory() as d:
        for storage in bag.STORAGES:
            report, rows, unfinished = score.score(small_bag(Path(d) / storage, storage))
            assert (report['n'], report['accuracy'], unfinished) == (1, 1.0, [])


@given(storage=st.sampled_from(sorted(bag.STORAGES)), which=st.sampled_from(['storage', 'metadata']),
       damage=st.one_of(st.floats(0, 1).map(lambda f: ('cut', f)),
                        st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255)), min_size=1,
                                 max_size=6).map(lambda f: ('flip', f))))
@FILES
def test_any_damaged_bag_is_a_bag_error(bag_copies, storage, which, damage):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / 'run'
        shutil.copytree(bag_copies[storage], path)
        target = path / 'metadata.yaml' if which == 'metadata' else \
            next(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
        data = bytearray(target.read_bytes())
        kind, how = damage
        if kind == 'cut':
            data = data[:int(how * len(data))]
        else:
            for f, b in how:
                data[min(int(f * len(data)), len(data) - 1)] = b
        target.write_bytes(bytes(data))
        try:
            report, _, _ = score.score(path)
        except (bag.BagError, WorldError) as e:
            assert str(e)
            return
        assert report['n'] in (0, 1)


@pytest.mark.parametrize('episode, outcome, why', [
    ({**EPISODE, 'goal': 'north'}, OUTCOME, 'the /episode of 2-1@1 is malformed: "goal" must be a pose'),
    ({k: v for k, v in EPISODE.items() if k != 'map'}, OUTCOME, '"map" must be a string'),
    ({**EPISODE, 'instruction_id': 7}, OUTCOME, 'an /episode message is malformed: "instruction_id"'),
    (EPISODE, {**OUTCOME, 'final_pose': [3, 0, 90]}, 'the /outcome of 2-1@1 is malformed: "final_pose"'),
    (EPISODE, {**OUTCOME, 'status': None}, '"status" must be a string'),
])
def test_bags_with_malformed_episode_messages_get_a_clear_error(tmp_path, episode, outcome, why):
    path = small_bag(tmp_path / 'run', 'mcap', episode, outcome)
    with pytest.raises(bag.BagError, match=why.replace('(', r'\(').replace('[', r'\[')):
        score.score(path)

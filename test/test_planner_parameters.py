"""Parameters a running planner takes: set over real DDS (rclpy's parameter client), applied from
the next instruction, refused with the reason when bad; configure-time ones only while unconfigured."""
import shutil
import time

from conftest import REPO
from helpers import graph
from helpers.graph import PATIENT, TIMEOUT, PlannerParameters, paused, running
from helpers.lifecycle import Lifecycle
from helpers.models import reader, walker, wanderer
from lifecycle_msgs.msg import Transition
from nav_msgs.msg import Path

from law_nav import decoding, greedy
from law_nav.checkpoint import load_policy
from law_nav.rerank import WEIGHT_FILE
from law_nav_sim.interface import EVERY_OBSERVATION, profile
from law_nav_sim.world import DEMO_WORLD, Pose, load_world

START = (0, 0, 90)
SPEAKER_L = REPO / 'models' / 'vdev-speaker' / 'l'   # the speaker of the shipped models/vdev/l's fold


def walled_demo(folder):
    """The demo world without the hall (1, 0)-(2, 0): a map file in ``folder``."""
    walled = folder / 'walled.xml'
    walled.write_text(DEMO_WORLD.read_text().replace(
        '<edge node1="1,0" node2="2,0" wall="fish" floor="blue"></edge>', ''))
    return walled


def from_start(c, text):
    """The outcome of ``text`` followed from the demo start (the sim reset to it first)."""
    return c.instruct(text, TIMEOUT, min_seq=c.reset_to(START))


def beam(policy, text, width, reorient, world='demo', reranker=None):
    """The actions offline beam decoding (``decoding.routes``) takes for ``text`` from the start."""
    [route] = decoding.routes(policy, [(load_world(world), Pose(*START), [text.split()])], width,
                              [reorient], reranker)
    return route.actions


def test_decoding_parameters_apply_from_the_next_instruction(tmp_path):
    """The reader (helpers.models) follows "go forward" one way per setting; each set changes the
    next instruction to what offline decoding does with the new settings."""
    policy, walled = load_policy(reader()), walled_demo(tmp_path)
    expected = {'greedy': greedy.follow(policy, load_world('demo'), Pose(*START), [['go', 'forward']])[0],
                'beam 2': beam(policy, 'go forward', 2, False),
                'beam 1': beam(policy, 'go forward', 1, False),
                'beam 2, reoriented': beam(policy, 'go forward', 2, True),
                'beam 1 on the walled world': beam(policy, 'go forward', 1, False, str(walled))}
    assert len({tuple(a) for a in expected.values()}) == 4   # only greedy and width 1 agree
    assert expected['greedy'] == expected['beam 1'] == ['forward'] * 3
    plans = []
    with running(reader(), 'speaker:=none') as (_, _, c):
        sub = c.create_subscription(Path, 'plan', plans.append, profile(EVERY_OBSERVATION))
        c.spin_until(lambda: sub.get_publisher_count() > 0, "the planner's /plan", TIMEOUT)
        params = PlannerParameters(c)
        graph.warm_up(c)
        seen = {'greedy': from_start(c, 'go forward')['actions']}
        plans_greedy = len(plans)
        assert params.set(max_steps=2) == {'max_steps': (True, '')}
        capped = from_start(c, 'go forward')
        assert params.set(max_steps=50, decode='beam', beam_width=2, reorient='off') == \
            {name: (True, '') for name in ('max_steps', 'decode', 'beam_width', 'reorient')}
        seen['beam 2'] = from_start(c, 'go forward')['actions']
        c.spin_until(lambda: len(plans) > plans_greedy, 'a /plan of beam decoding', TIMEOUT)
        params.set(beam_width=1)
        seen['beam 1'] = from_start(c, 'go forward')['actions']
        params.set(beam_width=2, reorient='first')
        seen['beam 2, reoriented'] = from_start(c, 'go forward')['actions']
        params.set(beam_width=1, reorient=False, world=str(walled))   # a bool: false is off
        seen['beam 1 on the walled world'] = from_start(c, 'go forward')['actions']
    assert seen == expected
    assert plans_greedy == 0   # greedy plans nothing
    assert (capped['status'], capped['actions']) == ('max_steps', ['forward'] * 2)


def test_scheduling_parameters_apply_from_the_next_instruction_and_a_running_one_keeps_its_own():
    """The wanderer (helpers.models) never stops: A walks on until the sim is paused just after
    observation_timeout is set to 1.0; A keeps its 600 s, B queues, queue_size 0 rejects C,
    reject rejects D, preempt lets E end A and B, and E (1.0 s) times out; then max_steps,
    attention and max_chars."""
    with running(wanderer(), PATIENT, 'max_steps:=1000') as (sim, _, c):
        params = PlannerParameters(c)
        c.send('go forward', 'A', min_seq=c.reset_to(START))
        c.spin_until(lambda: len(c.actions) >= 3, 'A underway', TIMEOUT)
        assert params.set(observation_timeout=1.0) == {'observation_timeout': (True, '')}
        sent = len(c.actions)
        c.spin_until(lambda: len(c.actions) >= sent + 2, 'A waits for answers after the set', TIMEOUT)
        with paused(sim):
            waited = time.monotonic() + 3
            c.send('go forward', 'B')
            assert params.set(queue_size=0) == {'queue_size': (True, '')}
            rejected_c = c.instruct('go forward', TIMEOUT, ident='C')
            c.spin_until(lambda: time.monotonic() > waited or 'A' in c.outcomes, '3 s', TIMEOUT)
            assert 'A' not in c.outcomes and 'B' not in c.outcomes   # A's answer: 600 s, B queued
            params.set(busy_policy='reject')
            rejected_d = c.instruct('go forward', TIMEOUT, ident='D')
            params.set(busy_policy='preempt')
            timed_out = c.instruct('go forward', TIMEOUT, ident='E')   # waits 1 s for A's answer
        a, b = c.outcome('A'), c.outcome('B')
        params.set(observation_timeout=60.0, max_steps=2, attention=True)
        attended = c.instruct('go forward', TIMEOUT, ident='F')
        params.set(max_chars=5)
        too_long = c.instruct('go forward', TIMEOUT, ident='G')
    assert (rejected_c['status'], rejected_c['reason']) == \
        ('rejected', 'queue full: 1 instruction waiting (queue_size 0)')
    assert (rejected_d['status'], rejected_d['reason']) == \
        ('rejected', 'busy with instruction A (busy_policy reject)')
    assert [(o['status'], o['reason']) for o in (a, b)] == [('preempted', 'preempted by instruction E')] * 2
    assert len(a['actions']) >= sent + 1 and b['actions'] == []   # A moved on after the set
    assert timed_out['status'] == 'timeout' and "answered action '" in timed_out['reason']
    assert 'within 1.0 s' in timed_out['reason']
    assert (attended['status'], len(attended['actions'])) == ('max_steps', 2)
    assert [s['actions'] for s in attended['attention']] == [attended['actions']]   # no stop: capped
    assert (too_long['status'], too_long['reason']) == \
        ('rejected', 'instruction too long: 10 characters (max_chars 5)')


def test_the_speaker_is_loaded_when_decode_becomes_beam_and_speaker_weight_reranks(tmp_path):
    """models/vdev/l decodes greedily (no speaker loaded); decode beam loads the speaker of its fold,
    and each speaker_weight chooses what offline reranking at that weight chooses. Without stored
    weights, speaker_weight auto is refused."""
    spoken = tmp_path / 'speaker'
    shutil.copytree(SPEAKER_L, spoken, ignore=shutil.ignore_patterns(WEIGHT_FILE))
    model = REPO / 'models' / 'vdev' / 'l'
    policy = load_policy(model)
    speakers = decoding.load_speaker(spoken, policy.meta)
    expected = {w: beam(policy, 'go forward', 10, False, reranker=decoding.Rerank(
        *speakers, decoding.speaker_weights(spoken, w))) for w in (0.0, 1.0)}
    assert expected[0.0] != expected[1.0]
    with running(model, f'speaker:={spoken}', 'speaker_weight:=0.0', 'reorient:=off') as (_, planner, c):
        params = PlannerParameters(c)
        graph.warm_up(c)
        assert 'no speaker' in planner.output()   # greedy: configure loaded none
        assert params.set(decode='beam') == {'decode': (True, '')}
        loaded = [line for line in planner.output().splitlines() if "set decode 'beam'" in line]
        seen = {0.0: from_start(c, 'go forward')['actions']}
        assert params.set(speaker_weight=1.0) == {'speaker_weight': (True, '')}   # a double: its text
        seen[1.0] = from_start(c, 'go forward')['actions']
        [(ok, why)] = params.set(speaker_weight='auto').values()
        assert from_start(c, 'go forward')['actions'] == seen[1.0]   # still 1.0
    assert seen == expected
    assert loaded and loaded[0].endswith(f'for the instructions that arrive from now on; speaker {spoken}')
    assert not ok and why.startswith(f'{spoken} has no {WEIGHT_FILE}: choose the speaker weight')


BAD = {   # name: (value, the reason it is refused)
    'decode': ('sample', "decode must be one of greedy, beam, not 'sample'"),
    'reorient': ('sideways', "reorient must be one of off, first, not 'sideways'"),
    'speaker_weight': (2.0, "speaker_weight must be auto or a number in [0, 1], not '2.0'"),
    'busy_policy': ('drop', "busy_policy must be one of queue, preempt, reject, not 'drop'"),
    'beam_width': (0, 'Parameter beam_width out of range. Min: 1, Max: 1000, value: 0'),
    'queue_size': (1001, 'Parameter queue_size out of range. Min: 0, Max: 1000, value: 1001'),
    'max_steps': (0, 'Parameter max_steps out of range. Min: 1, Max: 1000, value: 0'),
    'max_chars': (0, 'Parameter max_chars out of range. Min: 1, Max: 1000000, value: 0'),
    'observation_timeout': (0.0, 'Parameter observation_timeout out of range Min: 0.1, Max: 86400.0, '
                                 'value: 0.0'),
    'world': ('nowhere', "unknown world 'nowhere'"),
    'attention': ('yes', "Wrong parameter type, expected 'Type.BOOL' got 'Type.STRING'"),
}


def test_a_bad_value_is_refused_with_its_reason_and_the_planner_keeps_serving():
    with running(walker(), f'speaker:={SPEAKER_L}') as (_, planner, c):
        params = PlannerParameters(c)
        before = params.get(*BAD, 'decode')
        refused = params.set(**{name: value for name, (value, _) in BAD.items()})
        again = params.set(observation_timeout=3, decode=None)   # an integer; an unset value
        wrong_fold = params.set(decode='beam')   # the speaker asked for is not of the walker's fold
        after = params.get(*BAD, 'decode')
        out = c.instruct('go forward', TIMEOUT)   # greedy, as before
        assert planner.proc.poll() is None
        log = planner.output()
    assert {name: ok for name, (ok, _) in refused.items()} == dict.fromkeys(BAD, False)
    for name, (_, reason) in BAD.items():
        assert refused[name][1].startswith(reason), name
    assert again == {'observation_timeout': (False, "Wrong parameter type, expected 'Type.DOUBLE' got "
                                                    "'Type.INTEGER'"),
                     'decode': (False, 'decode: a planner parameter cannot be unset (undeclared)')}
    [(ok, why)] = wrong_fold.values()
    assert not ok and why.startswith(f'speaker {SPEAKER_L}: the speaker was trained on fold ')
    assert why.endswith("set speaker:=DIR to a speaker of the model's fold, or speaker:=none")
    assert after == before and before['decode'] == 'greedy'
    assert (out['status'], out['actions']) == ('stopped', ['forward'] * 3)
    assert "parameters refused: decode must be one of greedy, beam, not 'sample'" in log
    assert 'Traceback' not in log


def configure_time(name, state, transitions):
    return (False, f'{name}: read by configure, and the planner is {state}: to change it, {transitions}, '
                   f'set it, then configure and activate')


def test_configure_time_parameters_are_refused_on_a_configured_planner_with_how_to_change_them():
    """model, speaker and threads: refused while active and inactive, with the transitions to
    take; set while unconfigured, the next configure uses them. autostart is read-only."""
    with running(walker(), 'speaker:=none') as (_, planner, c):
        params, life = PlannerParameters(c), Lifecycle(c)
        graph.warm_up(c)
        active = params.set(model=str(reader()), speaker='', threads=2, autostart=False)
        mixed = params.set_atomically(decode='beam', model=str(reader()))
        assert params.get('decode', 'model') == {'decode': 'greedy', 'model': str(walker())}
        walked = from_start(c, 'turn right')['actions']   # the walker ignores the words
        assert life.transition(Transition.TRANSITION_DEACTIVATE)
        inactive = params.set(model=str(reader()))
        assert life.transition(Transition.TRANSITION_CLEANUP)
        unconfigured = params.set(model=str(reader()), threads=2)
        assert life.transition(Transition.TRANSITION_CONFIGURE)
        assert life.transition(Transition.TRANSITION_ACTIVATE)
        c.wait_planner(TIMEOUT)
        read = from_start(c, 'turn right')['actions']   # the reader faces a hall: it stops
        log = planner.output()
    assert active == {'model': configure_time('model', 'active', 'deactivate, cleanup'),
                      'speaker': configure_time('speaker', 'active', 'deactivate, cleanup'),
                      'threads': configure_time('threads', 'active', 'deactivate, cleanup'),
                      'autostart': (False, 'Trying to set a read-only parameter: autostart.')}
    assert mixed == configure_time('model', 'active', 'deactivate, cleanup')   # and decode is not set
    assert inactive == {'model': configure_time('model', 'inactive', 'cleanup')}
    assert unconfigured == {'model': (True, ''), 'threads': (True, '')}
    assert (walked, read) == (['forward'] * 3, [])
    assert f'ready: model {reader()} ' in log and '2 torch threads' in log

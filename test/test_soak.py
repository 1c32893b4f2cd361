"""Short versions of ``law-nav soak``: soak, burst and faults through the real sim and planner.

The long runs (docs/RELIABILITY.md) come from the same library calls with bigger numbers.
"""
import random

from conftest import REPO, needs_corpus
from helpers.models import HELD_OUT

from law_nav import reliability
from law_nav.cli import COMMANDS, soak
from law_nav.planner.jobs import parse_instruction

MODELS = REPO / 'models' / 'vdev'     # shipped: <map> never saw that map
MODEL = str(MODELS / HELD_OUT)


def test_garbage_has_the_outcome_id_it_says():
    rng = random.Random(3)
    for i in range(300):
        data, ident = reliability.garbage(rng, i)
        job, _ = parse_instruction(data)
        assert job.id == ident, data   # None: the planner gives it an automatic id


@needs_corpus
def test_soak_gives_every_instruction_exactly_one_outcome_and_holds_resources():
    s = reliability.soak(MODEL, HELD_OUT, 40, seed=5, garbage_share=0.25)
    assert s['kinds']['garbage'] > 0 and s['kinds']['corpus'] > 0
    assert (s['missing'], s['duplicates'], s['distinct'], s['outcomes']) == (0, {}, 40, 40)
    assert s['statuses'].get('rejected', 0) >= 1 and sum(s['statuses'].values()) == 40
    first, last = s['samples'][0], s['samples'][-1]
    for proc in ('sim', 'planner'):
        assert last[proc]['fds'] <= first[proc]['fds'] + 2
        assert last[proc]['threads'] <= first[proc]['threads'] + 2
    assert s['latency_ms']['first']['n'] > 0 and s['latency_ms']['last']['n'] > 0


@needs_corpus
def test_burst_under_each_busy_policy_is_as_documented():
    b = reliability.burst(MODEL, HELD_OUT, 40, queue_size=3)
    assert set(b) == {'queue', 'preempt', 'reject'}
    for policy, r in b.items():
        assert (r['missing'], r['duplicates'], r['outcomes']) == (0, 0, 40), policy
        assert r['documented'] and r['serves_after'], (policy, r)
    assert b['queue']['statuses']['rejected'] >= 40 - 1 - 3 - 10   # a few may finish meanwhile
    assert b['reject']['reasons'] == ['busy with instruction']
    assert b['preempt']['statuses']['preempted'] >= 30


@needs_corpus
def test_the_sim_and_the_planner_killed_and_restarted():
    sim = reliability.fault_sim(MODEL, HELD_OUT, 1)
    assert (sim['recovered'], sim['logged'], sim['once']) == (1, 1, 1), sim
    assert sim['statuses'] == {'preempted': 1} and sim['rows'][0]['says_restarted']
    planner = reliability.fault_planner(MODEL, HELD_OUT, 1, queued=2)
    assert (planner['recovered'], planner['once']) == (1, 1), planner
    assert planner['rows'][0]['lost'] >= 1 and planner['rows'][0]['kept']


@needs_corpus
def test_a_killed_recording_is_completed_by_resume():
    f = reliability.fault_record(MODELS, HELD_OUT, 1, limit=2, seed=2)
    assert (f['recovered'], f['logged'], f['once']) == (1, 1, 1), f


def test_the_page_has_a_row_for_every_part_and_the_command_that_made_it():
    results = {'soak': {'n': 10, 'kinds': {'corpus': 9, 'garbage': 1}, 'statuses': {'stopped': 10},
                        'outcomes': 10, 'distinct': 10, 'duplicates': {}, 'missing': 0, 'seconds': 3.0,
                        'samples': [{'i': 0, 'sim': {'rss_mib': 1.0, 'fds': 3, 'threads': 2},
                                     'planner': {'rss_mib': 1.0, 'fds': 3, 'threads': 2}}] * 2,
                        'window': 1, 'steps': 4,
                        'latency_ms': {'first': {'n': 2, 'median': 1.0, 'p99': 2.0},
                                       'last': {'n': 2, 'median': 1.0, 'p99': 2.0}}},
               'burst': {'queue': {'n': 5, 'publish_seconds': 0.1, 'outcomes': 5, 'missing': 0,
                                   'duplicates': 0, 'statuses': {'rejected': 4, 'stopped': 1},
                                   'reasons': ['queue full'], 'documented': True, 'serves_after': True}},
               'faults': {'sim': {'k': 1, 'statuses': {'preempted': 1}, 'recovered': 1, 'logged': 1,
                                  'once': 1, 'rows': []}}}
    page = reliability.markdown(results, 'nice law-nav soak -n 10', '2026-12-16')
    assert 'nice law-nav soak -n 10' in page and '| burst, busy_policy queue |' in page
    assert '| fault: kill -9 the sim mid-episode, restart it | 1 times |' in page
    assert reliability.held(results)
    assert not reliability.held({**results, 'soak': {**results['soak'], 'missing': 1}})
    assert COMMANDS['soak'][0] == soak.__name__

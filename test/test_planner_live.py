"""The planner node over real DDS: sim and planner subprocesses, a plain rclpy client here."""

import pytest
from conftest import needs_corpus
from helpers import graph
from helpers.models import HELD_OUT, held_out_model, held_out_sample, walker
from helpers.processes import sim_process

from law_nav import beam_search, corpus, greedy
from law_nav.checkpoint import load_policy
from law_nav_sim.world import DEMO_WORLD, Pose


def cases(singles, paragraphs):
    """(example, instruction, sentence tokens): texts the planner splits, and paragraphs also as
    their own corpus sentences, the way ``law-nav evaluate`` decodes them."""
    by_id = {e.id: e for e in corpus.load_single()}
    picked = held_out_sample(corpus.load_single(), singles, seed=11) + \
        held_out_sample(corpus.load_paragraphs(), paragraphs, seed=11)
    for e in picked:
        yield e, e.text, [corpus.tokenize(s) for s in corpus.split_sentences(e.text)]
        if e.sentence_ids:
            own = [by_id[i] for i in e.sentence_ids]
            yield e, [s.text for s in own], [s.tokens for s in own]


@needs_corpus
@pytest.mark.parametrize('decode', ['greedy', 'beam'])
def test_closed_loop_equals_offline_decoding_on_a_held_out_map(decode):
    model = held_out_model()
    policy, world = load_policy(model), corpus.world(HELD_OUT)
    examples = list(cases(*((30, 5) if decode == 'greedy' else (12, 3))))
    with graph.running(model, f'decode:={decode}', 'beam_width:=4', 'reorient:=off',
                       sim=(f'world:={HELD_OUT}', f'start:={list(examples[0][0].start)}')) as (_, _, c):
        for e, instruction, sentences in examples:
            out = c.instruct(instruction, graph.TIMEOUT, min_seq=c.reset_to(e.start))
            if decode == 'greedy':
                actions, poses = greedy.follow(policy, world, e.start, sentences)
            else:
                actions, poses = beam_search.follow(policy, world, e.start, sentences, 4)
            assert out['actions'] == actions, e.id
            assert [Pose(**p) for p in out['poses']] == poses, e.id
            assert out['status'] in ('stopped', 'max_steps') and out['replans'] == 0
            assert out['sentences'] == len(sentences)


def test_reject_policy_rejects_while_busy():
    with graph.running(walker(), 'busy_policy:=reject', graph.PATIENT) as (sim, _, c):
        with graph.waiting_on_a(c, sim, graph.warm_up(c)):
            busy = c.instruct('turn left', graph.TIMEOUT, ident='B')
            assert busy['status'] == 'rejected'
            assert busy['reason'] == 'busy with instruction A (busy_policy reject)'
        assert c.outcome('A')['status'] == 'stopped'
        assert c.instruct('go', graph.TIMEOUT, ident='C')['status'] == 'stopped'   # no longer busy


def test_preempt_policy_ends_the_running_one_and_never_acts_on_a_stale_observation():
    with graph.running(walker(), 'busy_policy:=preempt', graph.PATIENT) as (sim, _, c):
        with graph.waiting_on_a(c, sim, graph.warm_up(c)):   # forward, to (1, 0)
            c.send('walk', 'B')
            c.spin_until(lambda: 'A' in c.outcomes, 'A preempted', graph.TIMEOUT)
            c.send('go on', 'C')
            c.spin_until(lambda: 'B' in c.outcomes, 'B preempted', graph.TIMEOUT)
        a, b, cc = c.outcomes['A'], c.outcomes['B'], c.outcome('C')
        assert (a['status'], a['reason'], a['actions']) == ('preempted', 'preempted by instruction B', [])
        assert (b['status'], b['reason'], b['actions']) == ('preempted', 'preempted by instruction C', [])
        # C starts only once A's forward is answered: from (1, 0), not the stale (0, 0)
        assert cc['poses'][0] == {'x': 1, 'y': 0, 'heading': 90}
        assert (cc['status'], cc['actions'], cc['final_pose']) == ('stopped', ['forward'] * 2, graph.AT_WALL)


def test_no_sim_times_out_then_works_as_soon_as_the_sim_appears():
    with graph.planner_process(walker(), 'observation_timeout:=3.0') as planner, graph.client(sim=False) as c:
        out = c.instruct('go forward', graph.TIMEOUT, ident='early')
        assert out['status'] == 'timeout' and out['final_pose'] is None
        assert out['reason'] == 'no observation on /observation within 3.0 s: is the sim running?'
        with sim_process():
            c.wait_ready(graph.TIMEOUT)
            # the planner discovers the sim on its own time: until it has, an instruction still
            # times out for want of an observation; wait on those outcomes, not on a clock
            for attempt in range(int(graph.TIMEOUT / 3)):
                out = c.instruct('go forward', graph.TIMEOUT, ident=f'late {attempt}')
                if out['status'] != 'timeout':
                    break
                assert out['reason'] == 'no observation on /observation within 3.0 s: is the sim running?'
        assert (out['status'], out['actions'], out['final_pose']) == ('stopped', graph.WALK, graph.AT_WALL)
        assert planner.proc.poll() is None


def test_a_sim_that_stops_answering_times_out_and_its_late_answer_is_the_next_start():
    with graph.running(walker(), 'observation_timeout:=3.0') as (sim, _, c):
        with graph.waiting_on_a(c, sim, graph.warm_up(c)):
            out = c.outcome('A')
            assert out['status'] == 'timeout' and out['actions'] == []
            assert out['reason'].startswith("no observation answered action 'forward'")
        out = c.instruct('go forward', graph.TIMEOUT, ident='B')
        assert out['poses'][0] == {'x': 1, 'y': 0, 'heading': 90}   # after A's late forward
        assert (out['status'], out['final_pose']) == ('stopped', graph.AT_WALL)


def test_sim_restarted_mid_run():
    with graph.planner_process(walker(), 'observation_timeout:=60.0'), graph.client(sim=False) as c:
        with graph.frozen_sim(c):   # A's first action stays unanswered
            pass
        with sim_process('start:=[3,2,270]'):
            out = c.outcome('A')
            assert out['status'] == 'preempted' and 'restarted' in out['reason']
            graph.only_one_sim(c)   # else B's first action may go to the dead sim
            again = c.instruct('go forward', graph.TIMEOUT, ident='B')
        assert again['poses'][0] == {'x': 3, 'y': 2, 'heading': 270}
        assert (again['status'], again['actions']) == ('stopped', ['forward'] * 3)
        assert again['final_pose'] == {'x': 0, 'y': 2, 'heading': 270}


def test_ctrl_c_mid_run_exits_cleanly():
    with graph.running(walker(), graph.PATIENT) as (sim, planner, c):
        with graph.waiting_on_a(c, sim, graph.warm_up(c)):   # the worker waits for the answer
            assert planner.interrupt() == 0, planner.output()[-3000:]
        c.spin_until(lambda: 'planner' not in c.get_node_names(), 'the planner gone', graph.TIMEOUT)
        assert 'A' not in c.outcomes   # no outcome for the instruction it had
        assert 'Traceback' not in planner.output() and 'Exception' not in planner.output()


def test_beam_replans_over_dds_when_the_sim_world_differs_from_the_planners(tmp_path):
    walled = tmp_path / 'walled.xml'   # the sim's world lacks the hall (1, 0)-(2, 0)
    walled.write_text(DEMO_WORLD.read_text().replace(
        '<edge node1="1,0" node2="2,0" wall="fish" floor="blue"></edge>', ''))
    with graph.running(walker(), 'decode:=beam', 'reorient:=off', 'world:=demo', 'max_steps:=4',
                       sim=(f'world:={walled}',)) as (_, _, c):
        out = c.instruct('go forward', graph.TIMEOUT)
    assert (out['status'], out['actions'], out['replans']) == ('max_steps', ['forward'] * 4, 3)
    assert out['poses'][1:] == [{'x': 1, 'y': 0, 'heading': 90}] * 4   # blocked after the first

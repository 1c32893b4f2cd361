"""The planner as a managed node, /plan and /diagnostics: lifecycle services over real DDS."""
import math

from diagnostic_msgs.msg import DiagnosticStatus
from helpers import graph
from helpers.graph import (
    AT_WALL,
    PATIENT,
    TIMEOUT,
    WALK,
    client,
    first_action_of,
    paused,
    planner_process,
    running,
)
from helpers.lifecycle import Lifecycle
from helpers.models import walker
from helpers.processes import sim_process
from lifecycle_msgs.msg import Transition
from nav_msgs.msg import Path
from std_msgs.msg import String

from law_nav.ros.planner_client import planner_client
from law_nav.wire import STATUSES
from law_nav_sim.interface import EVERY_OBSERVATION, LATCHED, profile
from law_nav_sim.world import DEMO_WORLD


def served(c):
    """Whether the planner subscribes to /instruction and publishes /outcome."""
    return c.instruction_pub.get_subscription_count() > 0 and c.outcome_sub.get_publisher_count() > 0


def test_configure_activate_deactivate_cleanup_over_the_lifecycle_services():
    with sim_process() as sim, planner_process(walker(), 'autostart:=false'), \
            planner_client('law_nav_lifecycle') as c:
        c.wait_ready(TIMEOUT)
        life = Lifecycle(c)
        assert life.state() == 'unconfigured'
        level, values = life.status()
        assert level == DiagnosticStatus.WARN
        assert (values['state'], values['model'], values['members']) == ('unconfigured', '', '0')
        assert not served(c)

        assert life.transition(Transition.TRANSITION_CONFIGURE) and life.state() == 'inactive'
        c.spin_until(lambda: served(c), 'the configured planner', TIMEOUT)
        out = c.instruct('go forward', TIMEOUT)
        assert out['status'] == 'rejected' and 'inactive' in out['reason'] and out['actions'] == []
        assert life.status()[1]['members'] == '2'

        assert life.transition(Transition.TRANSITION_ACTIVATE) and life.state() == 'active'
        c.wait_planner(TIMEOUT)
        out = c.instruct('go forward', TIMEOUT)
        assert (out['status'], out['actions'], out['final_pose']) == ('stopped', WALK, AT_WALL)
        level, values = life.status()
        assert (level, values['state'], values['sim_connected']) == (DiagnosticStatus.OK, 'active', 'True')
        assert int(values['instructions_served']) == 2 and float(values['last_step_latency_ms']) > 0

        seq = c.reset_to([0, 0, 90])
        with paused(sim):   # the run waits for the answer to its first action
            first_action_of(c, 'go forward', 'inflight', min_seq=seq)
            assert life.transition(Transition.TRANSITION_DEACTIVATE)   # returns once it has ended
            assert 'inflight' in c.outcomes
        out = c.outcomes['inflight']
        assert (out['status'], out['reason']) == ('preempted', 'the planner was deactivated')
        assert life.state() == 'inactive'
        assert c.instruct('go forward', TIMEOUT)['status'] == 'rejected'

        assert life.transition(Transition.TRANSITION_CLEANUP) and life.state() == 'unconfigured'
        c.spin_until(lambda: not served(c), 'the planner endpoints removed', TIMEOUT)
        values = life.status()[1]
        assert (values['state'], values['model'], values['members']) == ('unconfigured', '', '0')

        assert life.transition(Transition.TRANSITION_CONFIGURE)   # and back: it serves again
        assert life.transition(Transition.TRANSITION_ACTIVATE)
        c.wait_planner(TIMEOUT)
        seq = c.reset_to([0, 0, 90])
        out = c.instruct('go forward', TIMEOUT, min_seq=seq)
        assert (out['status'], out['final_pose']) == ('stopped', AT_WALL)


def test_a_configure_that_fails_returns_to_unconfigured(tmp_path):
    """A model folder without member files: configure fails, logs why, and the node waits on."""
    with planner_process(tmp_path, 'autostart:=false') as planner, planner_client('law_nav_lifecycle') as c:
        life = Lifecycle(c)
        assert life.state() == 'unconfigured'
        assert not life.transition(Transition.TRANSITION_CONFIGURE)
        assert life.state() == 'unconfigured'
        assert life.status()[1]['state'] == 'unconfigured'
        why = f'configure failed: no member-*.pt model files in {tmp_path}'
        c.spin_until(lambda: why in planner.output(), 'the reason in the log', TIMEOUT)
        assert not served(c)
        assert not life.transition(Transition.TRANSITION_CONFIGURE)   # and again: still there, unconfigured
        assert life.state() == 'unconfigured' and planner.proc.poll() is None


ROUNDS = 3


def test_deactivate_ends_the_running_and_every_queued_instruction_preempted():
    """Rounds of: A waits for the paused sim, B and C wait in the queue (the diagnostics show it),
    deactivate; all three end preempted; activate again."""
    with sim_process() as sim, planner_process(walker(), PATIENT), graph.client() as c:
        life = Lifecycle(c)
        graph.warm_up(c)   # the planner hears the sim before a reset whose observation it must get
        for i in range(ROUNDS):
            ids = [f'A{i}', f'B{i}', f'C{i}']
            seq = c.reset_to([0, 0, 90])
            with paused(sim):
                first_action_of(c, 'go forward', ids[0], min_seq=seq)
                for ident in ids[1:]:
                    c.send('go forward', ident)
                level, _ = life.until(state='active', running=ids[0], queue_length='2')
                assert life.transition(Transition.TRANSITION_DEACTIVATE)
                c.spin_until(lambda i=ids: all(k in c.outcomes for k in i), 'the three outcomes', TIMEOUT)
            assert {k: (c.outcomes[k]['status'], c.outcomes[k]['reason']) for k in ids} == \
                {k: ('preempted', 'the planner was deactivated') for k in ids}
            assert [c.outcomes[k]['poses'] for k in ids[1:]] == [[], []]   # never started
            assert c.outcomes[ids[0]]['poses'] == [{'x': 0, 'y': 0, 'heading': 90}]
            level, _ = life.until(state='inactive', running='', queue_length='0')
            assert level == DiagnosticStatus.WARN
            assert life.transition(Transition.TRANSITION_ACTIVATE)
        out = c.instruct('go forward', TIMEOUT, min_seq=c.reset_to([0, 0, 90]))
        assert (out['status'], out['actions'], out['final_pose']) == ('stopped', WALK, AT_WALL)


def test_diagnostics_warn_while_no_sim_is_connected():
    with planner_process(walker()), graph.client(sim=False) as c:
        life = Lifecycle(c)
        level, values = life.until(state='active', sim_connected='False')
        assert (level, values['running'], values['queue_length']) == (DiagnosticStatus.WARN, '', '0')
        assert life.diagnostics[-1].message == 'active, no sim on /action, 0 instructions waiting'
        life.status()
        stamps = [m.header.stamp.sec + m.header.stamp.nanosec / 1e9 for m in life.messages[-2:]]
        assert 0.5 < stamps[1] - stamps[0] < 1.5   # once a second
        with sim_process():
            level, _ = life.until(state='active', sim_connected='True')
            assert level == DiagnosticStatus.OK
            assert life.diagnostics[-1].message == 'active, sim connected, 0 instructions waiting'


def test_shutdown_stops_the_worker_and_a_running_instruction_gets_no_outcome():
    with sim_process() as sim, planner_process(walker(), PATIENT) as planner, graph.client() as c:
        life = Lifecycle(c)
        seq = graph.warm_up(c)
        with paused(sim):
            first_action_of(c, 'go forward', 'inflight', min_seq=seq)
            assert life.transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)   # returns once it stopped
            assert planner.proc.wait(TIMEOUT) == 0   # then the process ends: its log is whole
        log = planner.output()
    assert 'inflight' not in c.outcomes
    assert not [line for line in log.splitlines() if 'instruction inflight: ' in line
                and line.split('instruction inflight: ')[1].startswith(tuple(STATUSES))]
    assert 'finalized (shutdown transition): exiting' in log and 'Traceback' not in log


def test_autostart_serves_at_once_and_reports_active():
    with running(walker()) as (_, _, c):
        life = Lifecycle(c)
        assert life.state() == 'active'
        assert c.instruct('go forward', TIMEOUT)['status'] == 'stopped'


def yaw(msg):
    q = msg.pose.orientation
    return 2 * math.atan2(q.z, q.w)


def test_beam_decoding_publishes_its_plan_on_plan():
    plans = []
    with running(walker(), 'decode:=beam', 'reorient:=off', 'beam_width:=2') as (_, _, c):
        c.create_subscription(Path, 'plan', plans.append, profile(LATCHED))
        out = c.instruct('go forward', TIMEOUT)
        c.spin_until(lambda: plans, '/plan', TIMEOUT)
    assert (out['status'], out['actions']) == ('stopped', WALK)
    [plan] = plans
    assert plan.header.frame_id == 'map'
    assert [(round(p.pose.position.x), round(-p.pose.position.y)) for p in plan.poses] == \
        [(p['x'], p['y']) for p in out['poses']]
    assert all(abs(yaw(p)) < 1e-9 for p in plan.poses)   # facing east all along


def test_an_impossible_transition_is_answered_false_and_the_planner_keeps_serving():
    """activate while unconfigured: rclpy 7.1.6 raised RCLError in its change_state callback
    ("Transition is not registered"), which ended the planner and left the client without an answer."""
    with sim_process(), planner_process(walker(), 'autostart:=false') as planner, \
            planner_client('law_nav_lifecycle') as c:
        c.wait_ready(TIMEOUT)
        life = Lifecycle(c)
        for impossible in (Transition.TRANSITION_ACTIVATE, Transition.TRANSITION_DEACTIVATE,
                           Transition.TRANSITION_CLEANUP, Transition.TRANSITION_ACTIVE_SHUTDOWN, 200):
            assert life.transition(impossible) is False and life.state() == 'unconfigured'
        assert life.transition(Transition.TRANSITION_CONFIGURE)
        assert life.transition(Transition.TRANSITION_CONFIGURE) is False and life.state() == 'inactive'
        assert life.transition(Transition.TRANSITION_ACTIVATE) and life.state() == 'active'
        c.wait_planner(TIMEOUT)
        assert c.instruct('go forward', TIMEOUT)['status'] == 'stopped'
        assert planner.proc.poll() is None
        log = planner.output()
    assert 'change_state refused: transition 3 (activate) is not possible in state unconfigured ' \
        '(possible: configure, shutdown)' in log
    assert 'transition 200 is not possible' in log and 'Traceback' not in log


def test_automatic_ids_stay_unique_across_cleanup_and_configure():
    with sim_process(), planner_process(walker()), client() as c:
        life = Lifecycle(c)
        c.instruction_pub.publish(String(data='go forward'))   # no id: the planner names it
        c.spin_until(lambda: 'auto-1' in c.outcomes, 'outcome auto-1', TIMEOUT)
        for transition in (Transition.TRANSITION_DEACTIVATE, Transition.TRANSITION_CLEANUP,
                           Transition.TRANSITION_CONFIGURE):
            assert life.transition(transition)
        c.spin_until(lambda: served(c), 'the configured planner', TIMEOUT)
        c.instruction_pub.publish(String(data='go forward'))   # inactive: rejected, named all the same
        c.spin_until(lambda: 'auto-2' in c.outcomes, 'outcome auto-2', TIMEOUT)
        assert c.outcomes['auto-2']['status'] == 'rejected'
        assert c.outcomes['auto-1']['status'] == 'stopped'   # not overwritten by a second auto-1


def test_the_shutdown_transition_ends_the_process():
    with sim_process(), planner_process(walker()) as planner, client() as c:
        life = Lifecycle(c)
        assert life.transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)   # answered before it exits
        assert planner.proc.wait(TIMEOUT) == 0
        log = planner.output()
    assert 'finalized (shutdown transition): exiting' in log and 'Traceback' not in log


def cells(plan):
    return [(round(p.pose.position.x), round(-p.pose.position.y)) for p in plan.poses]


def test_greedy_decoding_publishes_no_plan():
    plans = []
    with running(walker(), 'decode:=greedy') as (_, _, c):
        plan = c.create_subscription(Path, 'plan', plans.append, profile(EVERY_OBSERVATION))
        c.spin_until(lambda: plan.get_publisher_count() > 0, "the planner's /plan", TIMEOUT)
        out = c.instruct('go forward', TIMEOUT)
    assert (out['status'], out['actions'], plans) == ('stopped', WALK, [])


def test_a_replan_replaces_the_plan(tmp_path):
    """The sim's world lacks the hall (1, 0)-(2, 0) that the planner's copy (world demo) has: each
    forward planned there is blocked, and the rest is planned again from (1, 0) with the moves left."""
    walled = tmp_path / 'walled.xml'
    walled.write_text(DEMO_WORLD.read_text().replace(
        '<edge node1="1,0" node2="2,0" wall="fish" floor="blue"></edge>', ''))
    plans = []
    with running(walker(), 'decode:=beam', 'reorient:=off', 'beam_width:=2', 'world:=demo', 'max_steps:=4',
                 sim=[f'world:={walled}']) as (_, _, c):
        plan = c.create_subscription(Path, 'plan', plans.append, profile(EVERY_OBSERVATION))
        c.spin_until(lambda: plan.get_publisher_count() > 0, "the planner's /plan", TIMEOUT)
        out = c.instruct('go forward', TIMEOUT)
        c.spin_until(lambda: len(plans) == 4, 'four plans', TIMEOUT)
        late = []
        c.create_subscription(Path, 'plan', late.append, profile(LATCHED))
        c.spin_until(lambda: late, 'the latched /plan', TIMEOUT)
    assert (out['status'], out['actions'], out['replans']) == ('max_steps', ['forward'] * 4, 3)
    assert [cells(p) for p in plans] == [[(0, 0), (1, 0), (2, 0), (3, 0)],   # the first plan, then
                                         [(1, 0), (2, 0), (3, 0)],           # from (1, 0), 2 moves left,
                                         [(1, 0), (2, 0)], [(1, 0)]]         # 1, and none
    assert [cells(p) for p in late] == [[(1, 0)]]   # the last plan replaced the others

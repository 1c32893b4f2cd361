"""The recorder node records a live graph (sim, planner, a client here) over real DDS."""
import json
import re
import signal
import subprocess
import time

from builtin_interfaces.msg import Time
from helpers.graph import AT_WALL, TIMEOUT, WALK, running, warm_up
from helpers.models import walker
from helpers.processes import RECORDER, sim_process
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from law_nav import bag
from law_nav.ros.planner_client import planner_client
from law_nav_sim import rviz
from law_nav_sim.episode import load
from law_nav_sim.interface import DEFAULT_START, DEFAULT_WORLD

PROBE = 10.0   # seconds a probe's outcome gets to be recorded before the next probe


def recorded(path, topic=None):
    """The recorded (topic, message) pairs so far (the finished storage files), or of one topic."""
    try:
        return [(t, m) for t, _, m in bag.messages(path, None if topic is None else (topic,))]
    except bag.BagError:
        return []


def wait_recorded(path, ident, recorder, until):
    """Wait until the outcome of ``ident`` is in a finished storage file (split_outcomes:=1), or until
    ``until`` (monotonic seconds); return whether it is."""
    while ident not in [json.loads(m.data)['id'] for _, m in recorded(path, '/outcome')]:
        assert recorder.proc.poll() is None, recorder.output()
        if time.monotonic() > until:
            return False
        time.sleep(0.05)
    return True


def probe(c, recorder, path):
    """Instruct until one instruction is recorded whole, so every endpoint has matched the recorder
    (discovery matches each pair of endpoints on its own time); return the probe's instruction id."""
    c.spin_until(lambda: all(c.count_subscribers(t) > n for t, n in (('/outcome', 1), ('/action', 2),
                                                                     ('/observation', 2))),
                 'the recorder in the graph', TIMEOUT)
    deadline = time.monotonic() + TIMEOUT
    while True:
        seq = c.reset_to([0, 0, 90])
        ident = c.instruct('go forward', TIMEOUT, min_seq=seq)['id']   # walks 3 halls
        wait_recorded(path, ident, recorder, min(deadline, time.monotonic() + PROBE))
        found = recorded(path)
        seqs = {json.loads(m.data)['seq'] for t, m in found if t == '/observation'}
        start = [i for i, (t, m) in enumerate(found) if t == '/instruction' and ident in m.data]
        if start and seqs >= set(range(seq, seq + 4)) and \
                [m.data for t, m in found[start[0]:] if t == '/action'][:3] == WALK:
            return ident
        assert time.monotonic() < deadline, 'no probe was recorded whole'


def test_the_recorder_node_records_a_live_graph_and_closes_the_bag_on_sigterm(tmp_path):
    path = tmp_path / 'live'
    with running(walker()) as (_, _, c):
        warm_up(c)
        with sim_process(f'bag:={path}', 'split_outcomes:=1', command=RECORDER) as recorder:
            last_probe = probe(c, recorder, path)
            outcomes = [c.instruct('walk forward to the wall', TIMEOUT, min_seq=c.reset_to([0, 0, 90]))
                        for _ in range(2)]
            assert wait_recorded(path, outcomes[-1]['id'], recorder, time.monotonic() + TIMEOUT)
            hashes = {t: str(c.get_publishers_info_by_topic(t)[0].topic_type_hash)
                      for t in ('/observation', '/pose', '/action', '/outcome', *rviz.TOPICS)}
            assert recorder.interrupt(signal.SIGTERM) == 0, recorder.output()
    assert [o['actions'] for o in outcomes] == [WALK, WALK] and outcomes[-1]['final_pose'] == AT_WALL

    found = recorded(path)
    seqs = [json.loads(m.data)['seq'] for t, m in found if t == '/observation']
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))   # from the first one on, none dropped
    assert [json.loads(m.data) for t, m in found if t == '/outcome'][-2:] == outcomes
    instructions = [json.loads(m.data)['id'] for t, m in found if t == '/instruction']
    assert instructions[-3:] == [last_probe] + [o['id'] for o in outcomes]
    probe_at = next(i for i, (t, m) in enumerate(found) if t == '/instruction' and last_probe in m.data)
    assert [m.data for t, m in found[probe_at:] if t == '/action'] == (WALK + ['stop']) * 3
    poses = [(m.x, m.y) for t, m in found if t == '/pose']
    assert poses[-1] == (AT_WALL['x'], AT_WALL['y'])

    info = bag.read_metadata(path)
    assert info['storage_identifier'] == 'mcap' and len(info['relative_file_paths']) >= 4   # per outcome
    meta = {t['topic_metadata']['name']: t['topic_metadata'] for t in info['topics_with_message_count']}
    assert {t: meta[t]['type_description_hash'] for t in hashes} == hashes   # as rclpy reports them live
    decoded = 0
    for name in info['relative_file_paths']:
        with open(path / name, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            decoded += sum(1 for _ in reader.iter_decoded_messages())
    assert decoded == info['message_count'] == len(found)



LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
OUTCOME_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


def record_one(c, recorder, path, ident):
    """Publish an instruction and its outcome; wait until both are in a finished file (split_outcomes 1)."""
    c.spin_until(lambda: c.instruction_pub.get_subscription_count() > 0 and   # (our own /outcome
                 c.outcome_pub.get_subscription_count() > 1, 'the recorder subscribed', TIMEOUT)  # is one)
    c.send('go forward', ident)
    c.outcome_pub.publish(String(data=json.dumps({'id': ident, 'status': 'stopped'})))
    assert wait_recorded(path, ident, recorder, time.monotonic() + TIMEOUT), recorder.output()


def test_the_recorder_with_sqlite3_a_default_name_appending_and_sigint(tmp_path):
    """No sim or planner: this process publishes; /episode is latched, so a late recorder gets it."""
    episode = json.dumps({'id': 'late', 'task': 'single'})
    with planner_client('law_nav_feed') as c:
        c.outcome_pub = c.create_publisher(String, 'outcome', OUTCOME_QOS)
        c.create_publisher(String, 'episode', LATCHED_QOS).publish(String(data=episode))   # first
        with sim_process('storage:=sqlite3', 'split_outcomes:=1', command=RECORDER, cwd=tmp_path) as rec:
            c.spin_until(lambda: [p for p in tmp_path.iterdir()], 'the bag directory', TIMEOUT)
            [path] = list(tmp_path.iterdir())
            record_one(c, rec, path, 'one')
            assert rec.interrupt(signal.SIGINT) == 0, rec.output()
        assert re.fullmatch(r'law_nav_\d{4}_\d\d_\d\d-\d\d_\d\d_\d\d', path.name)   # the default name
        assert not (path / bag.PARTIAL).exists()          # Ctrl-C finished the open file
        info = bag.read_metadata(path)
        assert info['storage_identifier'] == 'sqlite3'
        assert all(p.endswith('.db3') for p in info['relative_file_paths'])
        assert ('/episode', episode) in [(t, m.data) for t, m in recorded(path)]   # latched, joined late
        before = len(info['relative_file_paths'])
        c.spin_until(lambda: c.instruction_pub.get_subscription_count() == 0 and
                     c.outcome_pub.get_subscription_count() == 1, 'the first recorder gone', TIMEOUT)
        other = subprocess.run(RECORDER + ['--ros-args', '-p', f'bag:={path}'], capture_output=True,
                               text=True, timeout=120)   # appending another storage is refused
        assert other.returncode == 1 and f'{path} holds sqlite3 storage files, not mcap' in other.stderr
        with sim_process(f'bag:={path}', 'storage:=sqlite3', 'split_outcomes:=1', command=RECORDER) as rec:
            record_one(c, rec, path, 'two')
            assert rec.interrupt(signal.SIGINT) == 0, rec.output()
    info = bag.read_metadata(path)
    assert len(info['relative_file_paths']) > before and info['storage_identifier'] == 'sqlite3'
    ids = [json.loads(m.data)['id'] for t, m in recorded(path) if t == '/instruction']
    assert ids == ['one', 'two']


def test_a_recorder_started_after_the_sim_records_its_latched_world_pose_and_observation(tmp_path):
    """No reset and no action: the sim publishes /map_markers, /robot_pose and /observation once, at
    start-up, before the recorder starts; the recorder gets them when it matches the sim (transient
    local), however late. Outcomes published here finish storage files until they are in one."""
    path, latched = tmp_path / 'late', ('/map_markers', '/robot_pose', '/observation')
    with sim_process(), planner_client('law_nav_late') as c:
        c.wait_ready(TIMEOUT)   # the sim's start-up messages are out
        started = divmod(time.time_ns(), 10**9)
        c.outcome_pub = c.create_publisher(String, 'outcome', OUTCOME_QOS)
        with sim_process(f'bag:={path}', 'split_outcomes:=1', command=RECORDER) as rec:
            c.spin_until(lambda: c.outcome_pub.get_subscription_count() > 1, 'the recorder on /outcome',
                         TIMEOUT)   # (our own /outcome subscription is one)
            deadline, k = time.monotonic() + TIMEOUT, 0
            while not set(latched) <= {t for t, _ in recorded(path)}:
                assert time.monotonic() < deadline, f'{latched} not all recorded'
                k += 1
                c.outcome_pub.publish(String(data=json.dumps({'id': f'split-{k}', 'status': 'stopped'})))
                wait_recorded(path, f'split-{k}', rec, min(deadline, time.monotonic() + PROBE))
            assert rec.interrupt(signal.SIGINT) == 0, rec.output()
    found = {topic: [m for t, m in recorded(path) if t == topic] for topic in latched}
    [markers], [pose], [observation] = found.values()   # each once
    assert [m.text for m in markers.markers if m.ns == 'item_labels'] == \
        [m.text for m in rviz.map_markers(load(DEFAULT_WORLD), Time()).markers if m.ns == 'item_labels']

    def xyzw(p):
        return p.position.x, p.position.y, p.orientation.z, p.orientation.w
    assert xyzw(pose.pose) == xyzw(rviz.pose_stamped(DEFAULT_START, Time()).pose)
    assert json.loads(observation.data)['seq'] == 1
    stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in (markers.markers[0], pose)]
    assert all(stamp < started for stamp in stamps)   # published before the recorder started


def test_a_burst_on_action_is_recorded_and_seen_whole(tmp_path):
    """55 actions published at once (no sim): the recorder's bag and a PlannerClient (as law-nav
    record and the tests use it) have every one, in order. With depth-10 subscriptions, the client
    kept the last 10 of 20, 55 or 200 (measured)."""
    burst = ['forward', 'left', 'right', 'stop', 'jump'] * 11
    path = tmp_path / 'burst'
    with planner_client('law_nav_burst') as pub, planner_client('law_nav_watch') as watch, \
            sim_process(f'bag:={path}', 'split_outcomes:=1', command=RECORDER) as rec:
        pub.outcome_pub = pub.create_publisher(String, 'outcome', OUTCOME_QOS)
        pub.spin_until(lambda: pub.outcome_pub.get_subscription_count() == 3,   # ours, watch, rec
                       'the recorder on /outcome', TIMEOUT)
        deadline, k = time.monotonic() + TIMEOUT, 0
        while True:   # until the recorder has matched (it records an outcome of ours)
            k += 1
            pub.outcome_pub.publish(String(data=json.dumps({'id': f'probe-{k}', 'status': 'stopped'})))
            if wait_recorded(path, f'probe-{k}', rec, min(deadline, time.monotonic() + PROBE)):
                break
            assert time.monotonic() < deadline, 'the recorder never recorded an outcome'
        pub.spin_until(lambda: pub.action_pub.get_subscription_count() == 3,   # ours, watch, recorder
                       'the recorder and the watcher on /action', TIMEOUT)
        watch.spin_until(lambda: watch.action_sub.get_publisher_count() == 2,   # pub's and its own
                         'the publisher on /action', TIMEOUT)
        for word in burst:            # no spinning in between: the subscribers fall behind
            pub.action_pub.publish(String(data=word))
        watch.spin_until(lambda: len(watch.actions) >= len(burst), 'the whole burst', TIMEOUT)
        deadline, n = time.monotonic() + TIMEOUT, 0
        while len([t for t, _ in recorded(path) if t == '/action']) < len(burst) and \
                time.monotonic() < deadline:   # an outcome finishes the file that holds them
            n += 1
            pub.outcome_pub.publish(String(data=json.dumps({'id': f'after-{n}', 'status': 'stopped'})))
            wait_recorded(path, f'after-{n}', rec, deadline)
        assert rec.interrupt(signal.SIGINT) == 0, rec.output()
    assert watch.actions == burst
    assert [m.data for t, m in recorded(path) if t == '/action'] == burst

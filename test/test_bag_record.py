"""law-nav record and score over real processes and DDS: score == evaluate, faults, --resume."""
import json
import math
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
from builtin_interfaces.msg import Time
from conftest import REPO, needs_corpus
from helpers import tf2
from helpers.models import HELD_OUT, held_out_model, mandarin_model
from helpers.processes import LAW_NAV
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from std_msgs.msg import String

from law_nav import bag, corpus, evaluate, folds, rerank, score
from law_nav import record as record_module
from law_nav.ros.planner_client import planner_client
from law_nav.ros.processes import die_with_parent
from law_nav_sim import rviz
from law_nav_sim.episode import load
from law_nav_sim.interface import RVIZ_TOPICS

TIMEOUT = 600   # seconds: generous, the machine is shared with training runs

pytestmark = needs_corpus


@pytest.fixture(scope='module')
def models(tmp_path_factory):
    """A --models folder whose held-out map folder is a model that never saw that map; ``grid`` uses
    the same model (it saw grid: good enough to test switching maps)."""
    folder = tmp_path_factory.mktemp('models')
    for name in (HELD_OUT, 'grid'):
        (folder / name).symlink_to(held_out_model())
    return folder


def record(models, path, *options, maps=(HELD_OUT,), env=None):
    return subprocess.Popen(LAW_NAV + ['record', '--models', str(models), '--bag', str(path), *options]
                            + [a for m in maps for a in ('--map', m)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=die_with_parent, env=env)


def finish(proc, timeout=TIMEOUT):
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def finished_files(path):
    try:
        return len(bag.read_metadata(path)['relative_file_paths'])
    except bag.BagError:
        return 0


def episodes_per_file(path):
    """How many /episode messages each storage file of a sqlite3 bag holds, in order."""
    counts = []
    for name in bag.read_metadata(path)['relative_file_paths']:
        with sqlite3.connect(path / name) as db:
            counts += db.execute("SELECT count(*) FROM messages JOIN topics ON messages.topic_id = topics.id "
                                 "WHERE topics.name = '/episode'").fetchone()
    return counts


def recording_underway(models, path, *options, maps=(HELD_OUT,)):
    """Start a recording and wait until it has finished a storage file (it holds finished
    episodes); return the running process."""
    proc = record(models, path, *options, maps=maps)
    deadline = time.monotonic() + TIMEOUT
    while not finished_files(path):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, 'no storage file finished'
        time.sleep(0.05)
    return proc


def killed_child(proc, module):
    """SIGKILL the recording's child running ``module``: the recording exits 1; return its stderr."""
    os.kill(child(proc.pid, module), signal.SIGKILL)
    status, _, err = finish(proc)
    assert status == 1, err
    return err


def stop_with(proc, sig):
    """Send ``sig`` to the recording: it exits 128 + sig and says it stopped early; return stderr."""
    proc.send_signal(sig)
    status, _, err = finish(proc)
    assert status == 128 + sig, err
    assert f'stopped early (interrupted by {sig.name})' in err
    return err


def child(pid, module, timeout=30):
    """The pid of the child process of ``pid`` running ``python -m module``.

    /proc's children lists are a best-effort snapshot (they can miss a child on a busy machine),
    so look again until the child shows up.
    """
    deadline = time.monotonic() + timeout
    while True:
        kids = [int(k) for f in Path(f'/proc/{pid}/task').glob('*/children') for k in f.read_text().split()]
        found = [k for k in kids if module in Path(f'/proc/{k}/cmdline').read_text().split('\0')]
        if len(found) == 1 or time.monotonic() > deadline:
            [pid_of_child] = found
            return pid_of_child
        time.sleep(0.1)


def assert_scores_like_evaluate(models, path, task, limit, tmp_path, maps=(HELD_OUT,), **options):
    """``law-nav score`` of the bag equals ``evaluate.evaluate`` with ``options`` (its keywords)."""
    done = subprocess.run(LAW_NAV + ['score', str(path), '--json', '--predictions',
                                     str(tmp_path / 'bag.jsonl')],
                          cwd=REPO, capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    ours = json.loads(done.stdout)
    with open(tmp_path / 'evaluate.jsonl', 'w') as out:
        theirs = evaluate.evaluate(models, task, maps=list(maps), limit=limit, predictions=out, **options)
    assert set(ours) == set(theirs)
    keys = ('n', 'accuracy', 'per_map', 'within', 'task', 'decode', 'beam', 'models', 'start', 'split',
            'reorient', 'heading')
    assert {k: ours[k] for k in keys} == {k: theirs[k] for k in keys}
    assert ours['n'] == limit * len(maps)

    def lines(name):
        return sorted((json.loads(line) for line in open(tmp_path / name)), key=lambda p: p['id'])
    assert lines('bag.jsonl') == lines('evaluate.jsonl')   # the same actions and final poses


def assert_one_block_per_episode(path):
    """Everything from one /episode message to the next belongs to that example (msg_docs/bag.md)."""
    blocks = []
    for topic, _, msg in bag.messages(path, ('/episode', '/instruction', '/observation', '/action',
                                             '/episode_end', '/outcome')):
        if topic == '/episode':
            blocks.append({'episode': json.loads(msg.data)})
        elif blocks:
            blocks[-1].setdefault(topic, []).append(msg.data if topic == '/action' else json.loads(msg.data))
    stopped = [b for b in blocks if [o['status'] for o in b.get('/outcome', [])] == ['stopped']]
    assert stopped
    for b in stopped:
        assert b['/instruction'][0]['id'] == b['/outcome'][0]['id'] == b['episode']['instruction_id']
        assert b['/instruction'][0]['sentences'] == b['episode']['sentences']
        assert b['/observation'][0]['result'] == 'reset' and b['/observation'][-1]['result'] == 'stopped'
        assert b['/action'] == b['/outcome'][0]['actions'] + ['stop'] and len(b['/episode_end']) == 1


def test_ctrl_c_keeps_every_finished_episode_and_resume_completes_it_as_evaluate_scores(models, tmp_path):
    path, options, maps = tmp_path / 'single', ['--limit', '12', '--split', '3'], (HELD_OUT, 'grid')
    proc = recording_underway(models, path, *options, maps=maps)
    stop_with(proc, signal.SIGINT)   # exit status 130
    report, _, unfinished = score.score(path)   # readable, with every finished episode
    assert 3 <= report['n'] < 24 and len(unfinished) <= 1   # at most the one in flight

    status, out, err = finish(record(models, path, *options, '--resume', maps=maps))
    assert status == 0, err
    assert f'{report["n"]} example(s) were finished earlier' in out
    assert f'recorded {24 - report["n"]} finished episode(s)' in out
    assert_scores_like_evaluate(models, path, 'single', 12, tmp_path, maps)   # both maps, one planner each
    assert_one_block_per_episode(path)
    names = {t['topic_metadata']['name']: t['message_count']
             for t in bag.read_metadata(path)['topics_with_message_count']}
    assert names['/episode'] >= 24 and names['/outcome'] >= 24 and names['/action'] > 24
    assert names['/observation'] > names['/action'] and names['/episode_end'] >= 24


@pytest.mark.parametrize('task, limit', [('single', 6), ('multi', 3)])
def test_a_bag_of_beam_speaker_and_reorientation_from_another_heading_scores_as_evaluate(
        models, tmp_path, task, limit):
    """The planner's decoding (beam, speaker, reorientation) through the nodes equals evaluate's."""
    speakers = tmp_path / 'speakers'
    shutil.copytree(REPO / 'models' / 'vdev-speaker' / HELD_OUT, speakers / HELD_OUT,
                    ignore=shutil.ignore_patterns(rerank.WEIGHT_FILE))
    rerank.store_weight(speakers / HELD_OUT, 'sentence', {'weight': 0.5, 'norm': 'sum'})
    rerank.store_weight(speakers / HELD_OUT, 'paragraph', {'weight': 0.3, 'norm': 'word'})
    path = tmp_path / 'bag'
    status, out, err = finish(record(models, path, '--task', task, '--limit', str(limit), '--decode', 'beam',
                                     '--beam', '3', '--speaker', str(speakers), '--speaker-weight', 'auto',
                                     '--reorient', 'unknown', '--start-heading', 'h+90'))
    assert status == 0, err
    assert_scores_like_evaluate(models, path, task, limit, tmp_path, decode='beam', beam=3,
                                heading='h+90', speakers=speakers, speaker_weight='auto', reorient='unknown')
    settings = json.loads(bag.read_metadata(path)['custom_data'][record_module.METADATA_KEY])
    assert {k: settings[k] for k in ('decode', 'beam', 'heading', 'reorient', 'speaker',
                                     'speaker_weight')} == \
        {'decode': 'beam', 'beam': 3, 'heading': 'h+90', 'reorient': 'unknown', 'speaker': str(speakers),
         'speaker_weight': 'auto'}
    sent = [json.loads(m.data) for t, _, m in bag.messages(path, ('/instruction',))]
    examples = [e for e, _ in folds.examples_of(task, HELD_OUT, heading='h+90')[:limit]]
    assert [m['reorient'] for m in sent] == [corpus.unknown_start(e) for e in examples]
    assert task == 'single' or all(m['reorient'] for m in sent)   # every paragraph starts unknown


def sail_pose(pose):
    """The SAIL pose {x, y, heading} of a geometry_msgs/Pose in frame map (msg_docs/rviz.md)."""
    yaw = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
    return {'x': round(pose.position.x), 'y': round(-pose.position.y),
            'heading': round(math.degrees(math.pi / 2 - yaw)) % 360}


def test_a_bag_holds_the_rviz_topics_with_their_qos_and_reads_back_as_bag_md_shows(models, tmp_path):
    """Beam decoding, so that the planner publishes /plan; the JSON topics still score as evaluate."""
    path, limit = tmp_path / 'rviz', 2
    status, _, err = finish(record(models, path, '--limit', str(limit), '--decode', 'beam', '--beam', '2'))
    assert status == 0, err
    with Reader(path) as reader:   # each topic's type and offered QoS, as a player reads them
        offered = {c.topic: (c.msgtype, c.ext.offered_qos_profiles) for c in reader.connections}
    for topic in RVIZ_TOPICS:
        msgtype, [qos] = offered[f'/{topic.name}']
        assert (msgtype, qos.reliability, qos.durability, qos.depth) == \
            (topic.type, QosReliability.RELIABLE,
             QosDurability.TRANSIENT_LOCAL if topic.qos.latched else QosDurability.VOLATILE, topic.qos.depth)
    assert offered['/map_markers'][1][0].durability == QosDurability.TRANSIENT_LOCAL   # replayed latched

    found = list(bag.messages(path))

    def of(topic):
        return [(t, m) for name, t, m in found if name == topic]
    observed = [json.loads(m.data)['pose'] for _, m in of('/observation')]   # start-up, resets, moves
    poses = [{'x': round(m.x), 'y': round(m.y), 'heading': round(math.degrees(m.theta)) % 360}
             for _, m in of('/pose')]
    assert [sail_pose(m.pose) for _, m in of('/robot_pose')] == observed == poses
    assert [sail_pose(m.poses[-1].pose) for _, m in of('/path')] == observed   # each ends where the robot is
    shown = [m for topic in ('/robot_pose', '/path', '/plan') for _, m in of(topic)] + \
        [k for _, m in of('/map_markers') for k in m.markers]
    assert {m.header.frame_id for m in shown} == {'map'}
    assert all(divmod(t, 10**9) >= (m.header.stamp.sec, m.header.stamp.nanosec)   # stamped, then recorded
               for t, m in of('/robot_pose'))
    last, ident = {}, None   # instruction id: the last /robot_pose before the next /episode
    for topic, _, m in found:
        if topic == '/episode':
            ident = json.loads(m.data)['instruction_id']
        elif topic == '/robot_pose' and ident:
            last[ident] = sail_pose(m.pose)
    final = {o['id']: o['final_pose'] for o in (json.loads(m.data) for _, m in of('/outcome'))}
    assert last == final and len(final) == limit   # an example's poses are all in its part of the bag

    def drawn(markers):
        return [(k.ns, k.id, k.type, k.text, len(k.points)) for k in markers.markers]
    world = drawn(rviz.map_markers(load(HELD_OUT), Time()))
    markers = of('/map_markers')   # at start-up and after each example's /reset (msg_docs/map_markers.md)
    assert len(markers) == 1 + limit and all(drawn(m) == world for _, m in markers)
    statuses = {s.name: {v.key: v.value for v in s.values} for _, m in of('/diagnostics') for s in m.status}
    assert statuses['sim']['world'] == HELD_OUT
    assert (statuses['planner']['model'], statuses['planner']['decode']) == \
        (str(folds.fold_folder(models, HELD_OUT)), 'beam')
    assert of('/plan') and all(m.poses for _, m in of('/plan'))
    assert_scores_like_evaluate(models, path, 'single', limit, tmp_path, decode='beam', beam=2)

    [snippet] = re.findall(r'```python\n(.*?)```', (REPO / 'msg_docs' / 'bag.md').read_text(), re.S)
    done = subprocess.run([sys.executable, '-c', snippet.replace("'runs/l-single'", repr(str(path)))],
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    topics = [f'{topic} {msgtype} {"TRANSIENT_LOCAL" if latched else "VOLATILE"}'
              for topic, (msgtype, latched, _) in bag.TOPICS.items()]
    messages = [f'{t} {topic} {m.pose.position.x} {m.pose.position.y}' if topic == '/robot_pose'
                else f'{t} {topic} {len(m.markers)} markers'
                for topic, t, m in found if topic in ('/robot_pose', '/map_markers')]
    assert done.stdout.splitlines() == topics + messages


def test_where_tf2_msgs_is_installed_the_bag_holds_the_robots_transform_on_tf(models, tmp_path):
    """With tf2_msgs (here the test build of msg_docs/tf.md) the sim publishes /tf and record records
    it with its QoS: map -> base_link at every pose the robot took, in order."""
    path = tmp_path / 'tf'
    status, _, err = finish(record(models, path, '--limit', '2', env=tf2.env()))
    assert status == 0, err
    with Reader(path) as reader:
        offered = {c.topic: (c.msgtype, c.ext.offered_qos_profiles) for c in reader.connections}
    msgtype, [qos] = offered['/tf']
    assert (msgtype, qos.reliability, qos.durability, qos.depth) == \
        ('tf2_msgs/msg/TFMessage', QosReliability.RELIABLE, QosDurability.VOLATILE, 100)
    found = list(bag.messages(path, ('/tf', '/observation')))
    transforms = [t for name, _, m in found if name == '/tf' for t in m.transforms]
    assert {(t.header.frame_id, t.child_frame_id) for t in transforms} == {('map', 'base_link')}
    poses = iter(sail_pose(SimpleNamespace(position=t.transform.translation,
                                           orientation=t.transform.rotation)) for t in transforms)
    observed = [json.loads(m.data)['pose'] for name, _, m in found if name == '/observation']
    moves = [p for p, before in zip(observed[1:], observed) if p != before]   # after start-up
    assert len(moves) > 3 and all(p in poses for p in moves), (observed, transforms)   # in order


def test_a_killed_planner_is_reported_and_resume_completes_the_bag(models, tmp_path):
    path, options = tmp_path / 'multi', ['--task', 'multi', '--limit', '5', '--storage', 'sqlite3',
                                         '--split', '1']
    proc = recording_underway(models, path, *options)
    err = killed_child(proc, 'law_nav.ros.planner_node')
    assert 'the planner exited with status -9' in err and 'run the same command with --resume' in err
    report, _, _ = score.score(path)
    assert 1 <= report['n'] < 5 and report['task'] == 'multi'

    status, _, err = finish(record(models, path, *options, '--resume'))
    assert status == 0, err
    assert bag.read_metadata(path)['storage_identifier'] == 'sqlite3'
    assert_scores_like_evaluate(models, path, 'multi', 5, tmp_path)
    # --split 1: a file per episode, and one for the episode the kill cut short (possibly none)
    episodes = episodes_per_file(path)
    assert set(episodes) <= {0, 1} and sum(episodes) >= 5, episodes


def test_a_killed_sim_is_reported_and_the_bag_stays_readable(models, tmp_path):
    path = tmp_path / 'sim'
    proc = recording_underway(models, path, '--limit', '40', '--split', '2')
    err = killed_child(proc, 'law_nav_sim.sim_node')
    assert 'the sim exited with status -9' in err
    report, _, _ = score.score(path)
    assert 2 <= report['n'] < 40


def test_sigterm_finishes_the_open_file_and_stops_the_children(models, tmp_path):
    path = tmp_path / 'term'
    proc = recording_underway(models, path, '--limit', '40', '--split', '2')
    kids = [child(proc.pid, m) for m in ('law_nav_sim.sim_node', 'law_nav.ros.planner_node')]
    stop_with(proc, signal.SIGTERM)   # exit status 143
    assert not any(Path(f'/proc/{k}').exists() for k in kids)
    assert not (path / bag.PARTIAL).exists()   # the open file was finished too
    report, _, unfinished = score.score(path)
    assert 2 <= report['n'] < 40 and len(unfinished) <= 1


def test_resume_refuses_other_settings_and_record_refuses_an_existing_bag(models, tmp_path):
    path = tmp_path / 'one'
    writer = bag.BagWriter(path)
    episode = {'task': 'single', 'models': str(models), 'decode': 'greedy', 'beam': 1, 'id': '3-1',
               'instruction_id': '3-1@test'}
    writer.write('/episode', 1, serialize_message(String(data=json.dumps(episode))))
    writer.close()
    status, _, err = finish(record(models, path, '--limit', '1'))
    assert status == 1 and 'exists; pass --resume' in err
    status, _, err = finish(record(models, path, '--limit', '1', '--decode', 'beam', '--resume'))
    assert status == 1 and "recorded with decode ['greedy'], not beam" in err
    old = tmp_path / 'old-multi'   # recorded before paragraphs started at their first sentence
    writer = bag.BagWriter(old)
    episode = {**episode, 'task': 'multi', 'id': '3', 'instruction_id': '3@test'}
    writer.write('/episode', 1, serialize_message(String(data=json.dumps(episode))))
    writer.close()
    status, _, err = finish(record(models, old, '--limit', '1', '--task', 'multi', '--resume'))
    assert status == 1 and "recorded with paragraph_start ['None'], not paragraph" in err


def test_a_mandarin_model_records_mandarin_sentences_and_scores_as_evaluate(tmp_path):
    models = tmp_path / 'models'
    models.mkdir()
    (models / HELD_OUT).symlink_to(mandarin_model('tiny'))
    path = tmp_path / 'zh'
    status, _, err = finish(record(models, path, '--limit', '4', '--task', 'multi'))
    assert status == 0, err
    episodes = score.episodes(path)
    zh = corpus.by_id('single', 'zh')
    assert [e['lang'] for e in episodes] == ['zh'] * 4
    assert all(e['sentences'] == [zh[i].text for i in e['sentence_ids']] for e in episodes)
    assert_scores_like_evaluate(models, path, 'multi', 4, tmp_path)
    assert score.score(path)[0]['lang'] == 'zh'


def test_a_sigkilled_recording_leaves_its_open_file_in_partial_and_resume_names_it(models, tmp_path):
    path = tmp_path / 'killed'
    proc = recording_underway(models, path, '--limit', '6', '--split', '2')
    partial = path / bag.PARTIAL
    deadline = time.monotonic() + TIMEOUT
    while not (partial.is_dir() and any(partial.iterdir())):   # the next file is open
        assert proc.poll() is None and time.monotonic() < deadline, 'no open storage file'
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    open_files = sorted(partial.iterdir())
    finished = bag.read_metadata(path)['relative_file_paths']
    assert open_files and not {p.name for p in open_files} & set(finished)
    report, _, _ = score.score(path)   # the finished files alone are a readable bag
    assert report['n'] >= 2
    status, out, err = finish(record(models, path, '--limit', '6', '--split', '2', '--resume'))
    assert status == 0, err
    for p in open_files:
        assert f'ignoring unfinished storage files of a killed recording: {p}' in out + err
    assert score.score(path)[0]['n'] == 6
    assert all(p.exists() for p in open_files)   # never read, never written again
    assert not {p.name for p in open_files} & set(bag.read_metadata(path)['relative_file_paths'])


def test_score_scores_nothing_in_a_bag_without_episodes(tmp_path):
    path = tmp_path / 'plain'
    writer = bag.BagWriter(path)
    outcome = {'id': 'x', 'status': 'stopped', 'final_pose': {'x': 0, 'y': 0, 'heading': 90}}
    writer.write('/instruction', 1, serialize_message(String(data='go forward')))
    writer.write('/outcome', 2, serialize_message(String(data=json.dumps(outcome))))
    writer.close()
    report, rows, unfinished = score.score(path)
    assert (report['n'], rows, unfinished) == (0, [], [])
    done = subprocess.run(LAW_NAV + ['score', str(path), '--json'], cwd=REPO, capture_output=True,
                          text=True, timeout=TIMEOUT)
    assert done.returncode == 1 and 'no finished episode in' in done.stderr and done.stdout == ''


def test_every_episode_key_is_documented_with_its_type(models, tmp_path):
    path = tmp_path / 'keys'
    status, _, err = finish(record(models, path, '--task', 'multi', '--limit', '1'))
    assert status == 0, err
    [episode] = [json.loads(m.data) for t, _, m in bag.messages(path, ('/episode',))]
    table = re.findall(r'^\| (`[^|]+`) \| ([^|]+) \|', (REPO / 'msg_docs' / 'episode.md').read_text(), re.M)
    kinds = {name.strip('` '): kind.strip() for names, kind in table for name in names.split(',')}
    assert set(kinds) == set(episode)
    python = {'string': str, 'int': int, 'pose': dict, 'list of strings': list}
    for key, value in episode.items():
        if kinds[key] == 'string or null':
            assert value is None or isinstance(value, str), key
        else:
            assert isinstance(value, python[kinds[key]]), (key, value)
    assert set(episode['start']) == set(episode['goal']) == {'x', 'y', 'heading'}
    assert (episode['index'], episode['total'], episode['task']) == (0, 1, 'multi')


def test_an_instruction_that_times_out_is_listed_as_failed_and_the_run_goes_on(models, tmp_path):
    """The sim is paused (SIGSTOP) in the middle of one of the run's episodes, until the planner's
    own timeout ends it; the run goes on with the next example and exits 1 naming it.

    The pause starts only once an action of the running instruction is seen and its outcome is not;
    if the episode still ended otherwise (its last action was answered before the pause took
    hold), the sim is resumed at once and a later episode is tried. No pause outlasts the planner's
    observation_timeout (10 s) by much, so record's own waits (60 s) never run out."""
    limit, path = 12, tmp_path / 'timeout'
    proc = record(models, path, '--limit', str(limit), '--split', '0')
    instructions = []   # (id, actions seen before it)
    with planner_client('law_nav_watch') as c:
        c.create_subscription(String, 'instruction',
                              lambda m: instructions.append((json.loads(m.data)['id'], len(c.actions))),
                              QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                         durability=DurabilityPolicy.VOLATILE))
        sim, timed_out = child(proc.pid, 'law_nav_sim.sim_node', TIMEOUT), None
        while timed_out is None:
            def running():
                assert proc.poll() is None, proc.communicate()
                assert len(instructions) < limit - 1, 'no episode could be paused'
                return instructions and instructions[-1][0] not in c.outcomes and \
                    len(c.actions) > instructions[-1][1]
            c.spin_until(running, 'an episode under way', TIMEOUT)
            ident = instructions[-1][0]
            os.kill(sim, signal.SIGSTOP)
            try:
                c.spin_until(lambda i=ident: i in c.outcomes, f'the outcome of {ident}', TIMEOUT)
            finally:
                os.kill(sim, signal.SIGCONT)
            if c.outcomes[ident]['status'] == 'timeout':
                timed_out = ident
        status, out, err = finish(proc)
    example = timed_out.split('@')[0]
    lines = err.splitlines()
    assert status == 1, err
    assert [line for line in lines if 'failed: ' in line] == \
        [f'law-nav record: failed: {example}: timeout: {c.outcomes[timed_out]["reason"]}']
    assert f'law-nav record: recorded {limit - 1} finished episode(s) into {path}' in lines
    assert not [line for line in lines if 'stopped early' in line], err
    outcomes = [json.loads(m.data) for t, _, m in bag.messages(path, ('/outcome',))]
    assert len(outcomes) == limit and outcomes[-1]['id'] != timed_out   # the run went on
    assert [o['status'] for o in outcomes if o['id'] == timed_out] == ['timeout']


def test_every_example_is_sent_as_the_sentences_evaluate_decodes():
    """A paragraph without corpus sentences (4 of them) goes out cut as evaluate cuts it, not as one."""
    for task in ('single', 'multi'):
        sent = record_module.test_set(task, corpus.MAPS, None)
        decoded = [words for name in corpus.MAPS for _, words in folds.examples_of(task, name)]
        assert [[corpus.tokenize(t) for t in texts] for _, texts in sent] == decoded
    paragraphs = record_module.test_set('multi', corpus.MAPS, None)
    assert any(not e.sentence_ids and len(texts) > 1 for e, texts in paragraphs)

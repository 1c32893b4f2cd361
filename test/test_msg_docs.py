"""msg_docs/ is complete and true: its examples match the sim, and its client script drives it."""
import json
import re
import subprocess
import sys
import time

from conftest import REPO, needs_corpus
from helpers import tf2
from helpers.processes import sim_process

from law_nav_sim.client import connect
from law_nav_sim.episode import Episodes
from law_nav_sim.interface import DEFAULT_START

DOCS = REPO / 'msg_docs'
INFRASTRUCTURE = ('/rosout', '/parameter_events', '/sim/')   # every node has these


def json_blocks(page):
    return [json.loads(b) for b in re.findall(r'```json\n(.*?)```', (DOCS / page).read_text(),
                                              re.S)]


def test_examples_are_what_the_sim_publishes():
    episodes = Episodes()
    first = episodes.reset('demo', DEFAULT_START)
    for action in ('forward', 'right', 'forward'):
        episodes.act(action)
    _, summary = episodes.act('stop')
    rejected, _ = episodes.act('jump')
    assert json_blocks('observation.md') == [first]
    assert json_blocks('episode_end.md') == [summary]
    [doc] = json_blocks('action.md')
    assert doc == {k: rejected[k] for k in doc}


def test_every_topic_service_and_parameter_is_documented():
    index = (DOCS / 'README.md').read_text()
    rows = dict(re.findall(r'^\| `(/\w+)` \| [^|]+ \| `([\w/]+)`', index, re.M))
    with sim_process(env=tf2.env()), connect('law_nav_docs') as client:   # with its /tf
        # endpoints can be matched before the graph knows the node's name
        client.spin_until(lambda: 'sim' in client.get_node_names(), 'the sim in the graph')
        deadline = time.monotonic() + 30   # discovery reports a node's endpoints one by one
        while True:
            graph = (client.get_publisher_names_and_types_by_node('sim', '/')
                     + client.get_subscriber_names_and_types_by_node('sim', '/')
                     + client.get_service_names_and_types_by_node('sim', '/'))
            endpoints = {name: types[0] for name, types in graph
                         if not name.startswith(INFRASTRUCTURE)}
            if endpoints == rows or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        names = client.parameters.list_parameters()
        client.spin_until(names.done, 'parameter list')
    assert endpoints == rows
    for name in endpoints:
        assert (DOCS / f'{name[1:]}.md').is_file()
    parameters = (DOCS / 'parameters.md').read_text()
    standard = {'use_sim_time', 'start_type_description_service'}   # every node has these
    for name in set(names.result().result.names) - standard:
        assert f'| `{name}` |' in parameters


def test_the_documented_client_script_drives_a_live_sim():
    with sim_process('start:=[3,2,270]'):
        done = subprocess.run([sys.executable, str(DOCS / 'drive_sim.py'),
                               'forward', 'left', 'forward', 'jump', 'stop'],
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == 'reset: episode 2: world demo, start [3, 2, 270]'
    assert [line.split(': ')[1].split()[0] for line in lines[1:-1]] == \
        ['reset', 'ok', 'ok', 'blocked', 'rejected', 'stopped']
    summary = json.loads(lines[-1].removeprefix('episode_end: '))
    assert summary['actions'] == ['forward', 'left', 'forward', 'stop']
    assert summary['final_pose'] == {'x': 2, 'y': 2, 'heading': 180}


@needs_corpus
def test_the_documented_reset_snippet_works():
    [snippet] = re.findall(r'```python\n(.*?)```', (DOCS / 'reset.md').read_text(), re.S)
    script = 'import rclpy\nfrom rclpy.node import Node\nrclpy.init()\nnode = Node("doc")\n'
    with sim_process():
        done = subprocess.run([sys.executable, '-c', script + snippet], capture_output=True,
                              text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == 'True episode 2: world grid, start [3, 5, 180]'

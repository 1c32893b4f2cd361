"""msg_docs/planner.md and outcome.md are complete and true."""
import json
import re

from conftest import REPO
from helpers.graph import TIMEOUT, client, planner_process
from helpers.models import walker
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from law_nav.planner.jobs import Job, outcome
from law_nav.planner.settings import Settings

DOCS = REPO / 'msg_docs'
INFRASTRUCTURE = ('/rosout', '/parameter_events', '/planner/')   # every node has these
STATUSES = {'stopped', 'max_steps', 'timeout', 'rejected', 'preempted'}


def table_rows(page):
    """{name: [cells after the name]} for the table rows of a page that start with a `name`."""
    rows = re.findall(r'^\| `([/\w]+)` \|(.*)\|$', (DOCS / page).read_text(), re.M)
    return {name: [c.strip() for c in rest.split('|')] for name, rest in rows}


def shown(default):
    return f'`{default}`' if default != '' else "`''`"


def test_every_endpoint_and_parameter_of_the_planner_is_documented():
    rows = table_rows('planner.md')
    documented = {name: cells[1].split()[0].strip('`') for name, cells in rows.items()
                  if name.startswith('/') and 'topic' in cells[0]}
    assert len(documented) == 6

    def found():
        graph = (c.get_publisher_names_and_types_by_node('planner', '/')
                 + c.get_subscriber_names_and_types_by_node('planner', '/'))
        return {name: types[0] for name, types in graph if not name.startswith(INFRASTRUCTURE)}

    with planner_process(walker()), client(sim=False) as c:
        c.spin_until(lambda: 'planner' in c.get_node_names(), 'the planner in the graph', TIMEOUT)
        # discovery reports a node's endpoints one by one: wait until all documented ones are there
        c.spin_until(lambda: set(documented) <= set(found()), 'the planner endpoints', TIMEOUT)
        graph = (c.get_publisher_names_and_types_by_node('planner', '/')
                 + c.get_subscriber_names_and_types_by_node('planner', '/'))
        parameters = AsyncParameterClient(c, 'planner')
        c.spin_until(parameters.services_are_ready, 'planner parameter services', TIMEOUT)
        names = parameters.list_parameters()
        c.spin_until(names.done, 'parameter list', TIMEOUT)
        # read at start-up, read-only afterwards (planner.md): every set is refused
        changes = [Parameter('decode', value='beam'), Parameter('max_steps', value=3),
                   Parameter('observation_timeout', value=1.0), Parameter('model', value='/tmp')]
        refused = parameters.set_parameters(changes)
        c.spin_until(refused.done, 'set_parameters response', TIMEOUT)
        kept = parameters.get_parameters([p.name for p in changes])
        c.spin_until(kept.done, 'get_parameters response', TIMEOUT)
    assert [r.successful for r in refused.result().results] == [False] * 4
    assert all('read-only' in r.reason for r in refused.result().results)
    assert [v.string_value or v.integer_value or v.double_value for v in kept.result().values] == \
        ['greedy', 50, 10.0, str(walker())]
    endpoints = {name: types[0] for name, types in graph if not name.startswith(INFRASTRUCTURE)}
    assert {name: rows[name][1].split()[0].strip('`') for name in endpoints} == endpoints
    assert endpoints == documented   # both ways: nothing undocumented, nothing documented missing
    for name in endpoints:
        assert (DOCS / f'{name[1:]}.md').is_file()
    standard = {'use_sim_time', 'start_type_description_service'}   # every node has these
    assert set(names.result().result.names) - standard == \
        {'model', 'speaker', 'threads', 'autostart', *Settings.descriptions()}
    for name, (default, _) in Settings.descriptions().items():
        assert rows[name][1] == shown(default), name


def test_the_outcome_page_documents_every_key_and_its_example_is_one():
    rows = table_rows('outcome.md')
    real = outcome(Job('1', 'go', ['go']), 'stopped', 'why')
    assert set(rows) == set(real) | STATUSES | {'attention'}   # attention: only when asked for
    [example] = [json.loads(b) for b in re.findall(r'```json\n(.*?)```',
                                                   (DOCS / 'outcome.md').read_text(), re.S)]
    assert {k: type(v) for k, v in example.items()} == \
        {k: type(v) for k, v in {**real, 'final_pose': {}, 'final_seq': 0}.items()}

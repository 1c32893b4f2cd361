"""msg_docs/planner.md and outcome.md are complete and true."""
import json
import re

from conftest import REPO
from helpers.graph import TIMEOUT, PlannerParameters, client, planner_process
from helpers.models import walker
from rclpy.action import get_action_server_names_and_types_by_node

from law_nav.planner.jobs import Job, outcome
from law_nav.planner.settings import Settings
from law_nav.ros.planner_node import CONFIGURE_TIME, RUN_TIME, START_UP

DOCS = REPO / 'msg_docs'
# every node has these; an action's own topics (its row is the action's)
INFRASTRUCTURE = ('/rosout', '/parameter_events', '/planner/', '/follow_instruction/_action/')
STATUSES = {'stopped', 'max_steps', 'timeout', 'rejected', 'preempted'}
STANDARD = {'use_sim_time', 'start_type_description_service'}   # parameters every node has
WHEN = {'run time': RUN_TIME, 'configure': CONFIGURE_TIME, 'start-up': START_UP}   # the set column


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
    actions = {name: cells[1].strip('`') for name, cells in rows.items() if cells[0] == 'action server'}
    assert len(documented) == 7
    assert actions == {'/follow_instruction': 'law_nav_interfaces/action/FollowInstruction'}

    def found():
        graph = (c.get_publisher_names_and_types_by_node('planner', '/')
                 + c.get_subscriber_names_and_types_by_node('planner', '/'))
        return {name: types[0] for name, types in graph if not name.startswith(INFRASTRUCTURE)}

    with planner_process(walker()), client(sim=False) as c:
        c.spin_until(lambda: 'planner' in c.get_node_names(), 'the planner in the graph', TIMEOUT)
        # discovery reports a node's endpoints one by one: wait until all documented ones are there
        c.spin_until(lambda: set(documented) <= set(found()), 'the planner endpoints', TIMEOUT)
        served = {name: types[0]
                  for name, types in get_action_server_names_and_types_by_node(c, 'planner', '/')}
        graph = (c.get_publisher_names_and_types_by_node('planner', '/')
                 + c.get_subscriber_names_and_types_by_node('planner', '/'))
        parameters = PlannerParameters(c)
        names = c.call(parameters.client.list_parameters(), 'parameter list', TIMEOUT).result.names
        described = parameters.describe(*set(names) - STANDARD)
    endpoints = {name: types[0] for name, types in graph if not name.startswith(INFRASTRUCTURE)}
    assert {name: rows[name][1].split()[0].strip('`') for name in endpoints} == endpoints
    assert endpoints == documented   # both ways: nothing undocumented, nothing documented missing
    assert served == actions
    for name in {**endpoints, **actions}:
        assert (DOCS / f'{name[1:]}.md').is_file()
    assert set(described) == {'model', 'speaker', 'threads', 'autostart', *Settings.descriptions()}
    for name, (default, _) in Settings.descriptions().items():
        assert rows[name][1] == shown(default), name
    for name, descriptor in described.items():   # when it may be set, and its range: as documented
        kind, _, when, _ = rows[name]
        assert (descriptor.additional_constraints, descriptor.read_only) == (WHEN[when], when == 'start-up')
        ranges = descriptor.integer_range or descriptor.floating_point_range
        assert [(r.from_value, r.to_value) for r in ranges] == \
            [(float(low), float(high)) for low, high in re.findall(r'([\d.]+) to ([\d.]+)', kind)], name


def test_the_outcome_page_documents_every_key_and_its_example_is_one():
    rows = table_rows('outcome.md')
    real = outcome(Job('1', 'go', ['go']), 'stopped', 'why')
    assert set(rows) == set(real) | STATUSES | {'attention'}   # attention: only when asked for
    [example] = [json.loads(b) for b in re.findall(r'```json\n(.*?)```',
                                                   (DOCS / 'outcome.md').read_text(), re.S)]
    assert {k: type(v) for k, v in example.items()} == \
        {k: type(v) for k, v in {**real, 'final_pose': {}, 'final_seq': 0}.items()}

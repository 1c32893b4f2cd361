"""msg_docs/hosts.md on loopback: a domain is a graph of its own, DDS uses the domain's UDP ports, and
the sim and the planner find each other through a Fast DDS discovery server.

Processes with ROS_DISCOVERY_SERVER pointing at 127.0.0.1 meet nobody until a
``fastdds discovery`` server runs there (so simple discovery is off); then a client meets the sim,
and ``law-nav demo`` (the sim and the planner as two processes) runs through a server.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest
from conftest import REPO, ros_domain
from helpers.graph import STARTUP, TIMEOUT
from helpers.models import walker
from helpers.processes import LAW_NAV, sim_process

from law_nav.ros.planner_client import planner_client
from law_nav_sim.client import SimClient, connect

FASTDDS = shutil.which('fastdds') or str(Path(sys.executable).with_name('fastdds'))
# How long a sim and a client that must not meet are given to meet: on one domain, with simple
# discovery, they match on localhost in well under a second.
ALONE = 10.0


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def udp_ports(pid):
    """The UDP ports that process ``pid`` has bound."""
    inodes = set()
    for fd in Path(f'/proc/{pid}/fd').iterdir():
        target = os.readlink(fd)
        if target.startswith('socket:['):
            inodes.add(target[len('socket:['):-1])
    rows = [row.split() for table in ('udp', 'udp6')
            for row in Path(f'/proc/{pid}/net/{table}').read_text().splitlines()[1:]]
    return {int(cols[1].rsplit(':', 1)[1], 16) for cols in rows if cols[9] in inodes}


def test_a_domain_is_a_graph_of_its_own_on_its_own_udp_ports(domain):
    with sim_process() as sim:
        with ros_domain() as other, planner_client('law_nav_other_domain', SimClient) as c:
            c.spin_until(lambda: '[sim]: ready' in sim.output(), 'the sim ready', STARTUP)
            with pytest.raises(TimeoutError):   # a client on another domain never meets the sim
                c.wait_ready(ALONE)
        assert other != domain
        with connect('law_nav_same_domain', TIMEOUT) as c:   # one on the sim's domain does
            assert c.observation['result'] == 'reset'
        ports = udp_ports(sim.proc.pid)
        assert {p for p in ports if 7400 + 250 * domain <= p < 7400 + 250 * (domain + 1)}, ports


@contextmanager
def discovery_server(port):
    """A discovery server on 127.0.0.1:``port``: ``fastdds`` (a shell script that runs a Python
    script that runs the server) in a process group of its own, all of which is ended afterwards."""
    server = subprocess.Popen([FASTDDS, 'discovery', '-i', '0', '-l', '127.0.0.1', '-p', str(port)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              start_new_session=True)
    try:
        assert 'Server is running' in server.stdout.readline() + server.stdout.readline()
        yield
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(30)


# The client of the server test, in a process of its own: a Fast DDS participant made under
# ROS_DISCOVERY_SERVER leaves the process unable to meet anyone by simple discovery afterwards
# (measured: every later in-process client of the suite waited for ever), so pytest makes none.
# It prints whether it met the sim alone, waits for a line on stdin (the server is up), then
# prints the result of the observation it gets.
SERVER_CLIENT = """
import sys
from law_nav.ros.planner_client import planner_client
from law_nav_sim.client import SimClient
alone, timeout = map(float, sys.argv[1:])
with planner_client('law_nav_discovery', SimClient) as c:
    try:
        c.wait_ready(alone)
        print('met', flush=True)
    except TimeoutError:
        print('alone', c.action_pub.get_subscription_count(), c.observation, flush=True)
    sys.stdin.readline()
    print(c.wait_ready(timeout)['result'], flush=True)
"""


def test_the_graph_meets_through_the_discovery_server_only(monkeypatch):
    port = free_udp_port()
    monkeypatch.setenv('ROS_DISCOVERY_SERVER', f'127.0.0.1:{port}')   # for the children
    with sim_process() as sim:
        deadline = time.monotonic() + STARTUP
        while '[sim]: ready' not in sim.output():
            assert sim.proc.poll() is None and time.monotonic() < deadline, sim.output()
            time.sleep(0.05)
        client = subprocess.Popen([sys.executable, '-c', SERVER_CLIENT, str(ALONE), str(TIMEOUT)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=REPO)
        try:
            assert client.stdout.readline().split() == ['alone', '0', 'None']
            with discovery_server(port):
                client.stdin.write('\n')
                client.stdin.flush()
                assert client.stdout.readline().strip() == 'reset'
            assert client.wait(TIMEOUT) == 0
        finally:
            if client.poll() is None:
                client.kill()
            client.wait()
    port = free_udp_port()   # a server of its own for the demo
    monkeypatch.setenv('ROS_DISCOVERY_SERVER', f'127.0.0.1:{port}')
    with discovery_server(port):
        done = subprocess.run([*LAW_NAV, 'demo', '--model', str(walker()), '--instruction', 'go forward',
                               '--json'], capture_output=True, text=True, timeout=300, cwd=REPO)
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout.splitlines()[-1])
    assert outcome['status'] == 'stopped' and outcome['actions'] == ['forward'] * 3, outcome

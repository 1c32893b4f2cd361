"""The sim and the planner find each other through a Fast DDS discovery server (msg_docs/hosts.md).

On loopback: a ``fastdds discovery`` server on 127.0.0.1, and ``law-nav demo`` (the sim and the
planner as two processes) with ROS_DISCOVERY_SERVER pointing at it.
"""
import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO
from helpers.models import walker
from helpers.processes import LAW_NAV

FASTDDS = shutil.which('fastdds') or str(Path(sys.executable).with_name('fastdds'))


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def discovery_server():
    port = free_udp_port()
    server = subprocess.Popen([FASTDDS, 'discovery', '-i', '0', '-l', '127.0.0.1', '-p', str(port)],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert 'Server is running' in server.stdout.readline() + server.stdout.readline()
        yield f'127.0.0.1:{port}'
    finally:
        server.terminate()
        server.wait(30)


def test_the_demo_runs_through_a_discovery_server(discovery_server, domain):
    env = {**os.environ, 'ROS_DISCOVERY_SERVER': discovery_server, 'ROS_DOMAIN_ID': str(domain)}
    done = subprocess.run([*LAW_NAV, 'demo', '--model', str(walker()),
                           '--instruction', 'go forward', '--json'],
                          capture_output=True, text=True, timeout=300, env=env, cwd=REPO)
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout.splitlines()[-1])
    assert outcome['status'] == 'stopped' and outcome['actions'], outcome

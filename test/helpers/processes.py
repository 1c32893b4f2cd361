"""The tests' process runner: a sim (or any node) as a subprocess, over real DDS.

It is ``law_nav.ros.processes.Child``, the runner every ``law-nav`` command that starts nodes uses.
"""
import shutil
import subprocess
import sys
from contextlib import contextmanager

from conftest import REPO

from law_nav.ros.processes import RECORDER as RECORDER_MODULE
from law_nav.ros.processes import SIM as SIM_MODULE
from law_nav.ros.processes import Child

SIM = [sys.executable, '-m', SIM_MODULE]
RECORDER = [sys.executable, '-m', RECORDER_MODULE]
LAW_NAV = [sys.executable, '-m', 'law_nav.cli']   # the law-nav command of this checkout
STOP_TIMEOUT = 30
SOURCES = ('setup.py', 'setup.cfg', 'package.xml', 'resource', 'law_nav', 'law_nav_sim',
           'msg_docs', 'rviz', 'launch')


@contextmanager
def sim_process(*params, command=SIM, env=None, cwd=REPO):
    """Run a sim with ``-p name:=value`` parameters; interrupt it afterwards."""
    sim = Child('sim', command, params, env=env, cwd=cwd, stop_timeout=STOP_TIMEOUT, dump_stacks=True)
    try:
        yield sim
    finally:
        sim.stop()


def copy_source(dest):
    """Copy the package sources (builds write into the source tree, so never build in REPO)."""
    dest.mkdir(parents=True)
    for name in SOURCES:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns('__pycache__'))
        else:
            shutil.copy2(src, dest / name)
    return dest


def run(args, **kwargs):
    """Run a command; assert it exits 0 and return its stdout."""
    done = subprocess.run(args, capture_output=True, text=True, timeout=120, **kwargs)
    assert done.returncode == 0, f'{args}\n{done.stdout}\n{done.stderr}'
    return done.stdout

"""Helpers for tests that talk to a live sim over real DDS: the sim runs as a subprocess."""
import signal
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager

from conftest import REPO

SIM = [sys.executable, '-m', 'law_nav_sim.sim_node']
STOP_TIMEOUT = 30


class SimProcess:
    """A running sim subprocess with its combined stdout and stderr in a temporary file."""

    def __init__(self, command, params, env=None, cwd=REPO):
        self.log = tempfile.TemporaryFile(mode='w+')
        args = ['--ros-args'] + [a for p in params for a in ('-p', p)] if params else []
        self.proc = subprocess.Popen(list(command) + args, stdout=self.log,
                                     stderr=subprocess.STDOUT, text=True, env=env, cwd=cwd)

    def output(self):
        self.log.seek(0)
        return self.log.read()

    def interrupt(self, sig=signal.SIGINT):
        """Send ``sig`` (Ctrl-C by default) and return the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGUSR1)   # run_node: every thread's stack to the log
            time.sleep(2)
            self.proc.kill()
            return self.proc.wait()


@contextmanager
def sim_process(*params, command=SIM, env=None, cwd=REPO):
    """Run a sim with ``-p name:=value`` parameters; interrupt it afterwards."""
    sim = SimProcess(command, params, env, cwd)
    try:
        yield sim
    finally:
        sim.interrupt()
        sim.log.close()

"""Child processes of the law_nav graph (the sim, the planner, the recorder) and how to stop them.

Every command that starts nodes (``law-nav demo``, ``up``, ``record``, ``soak``, ``bench-planner``)
and the tests' process runner use ``Child``: the output goes to a temporary file (or is shown), a
child gets SIGTERM when its parent dies, and ``stop`` sends Ctrl-C, then kills it if it hangs
(``stop_all``: a second Ctrl-C kills at once).
"""
import ctypes
import os
import signal
import subprocess
import sys
import tempfile
import time

SIM = 'law_nav_sim.sim_node'            # the modules that ``python -m`` runs as nodes
PLANNER = 'law_nav.ros.planner_node'
RECORDER = 'law_nav.ros.recorder_node'
STARTUP = 120.0    # seconds for both processes to come up (importing torch on a busy machine)
STOP = 15.0        # seconds a child gets to exit after Ctrl-C


def die_with_parent():
    """In the child, before exec: get SIGTERM when the parent dies, even by SIGKILL (Linux)."""
    PR_SET_PDEATHSIG = 1
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def command(module):
    """The argv that runs ``module`` (a node module, or an argv list, taken as it is)."""
    return [sys.executable, '-m', module] if isinstance(module, str) else list(module)


def sim_params(world, start):
    """The sim's ``-p`` parameters for ``world`` and a start pose ``[x, y, heading]``."""
    return [f'world:={world}', f'start:=[{",".join(map(str, start))}]']


class Child:
    """A child process (sim, planner, recorder) with its combined output in a temporary file.

    ``module`` is a module to run with ``python -m`` or a whole argv; ``params`` become
    ``--ros-args -p NAME:=VALUE ...``. With ``show`` the output goes to this process's stdout and
    stderr instead.
    """

    def __init__(self, name, module, params=(), show=False, env=None, cwd=None, stop_timeout=STOP,
                 dump_stacks=False):
        """Start the process; with ``dump_stacks`` a child that ignores Ctrl-C gets SIGUSR1 first."""
        self.name, self.stop_timeout, self.dump_stacks = name, stop_timeout, dump_stacks
        self.log = None if show else tempfile.TemporaryFile(mode='w+')
        args = ['--ros-args'] + [a for p in params for a in ('-p', p)] if params else []
        self.proc = subprocess.Popen(command(module) + args, stdout=self.log,
                                     stderr=None if show else subprocess.STDOUT, text=True,
                                     env=env, cwd=cwd, preexec_fn=die_with_parent)

    def output(self):
        """Everything the child printed so far ('' with ``show``)."""
        if self.log is None:
            return ''
        self.log.seek(0)
        return self.log.read()

    def check(self):
        """Raise RuntimeError with the child's output if it has exited."""
        if self.proc.poll() is not None:
            output = '(its output is above)' if self.log is None else self.output().strip()
            raise RuntimeError(f'the {self.name} exited with status {self.proc.returncode}:\n'
                               + output)

    def interrupt(self, sig=signal.SIGINT):
        """Send ``sig`` (Ctrl-C by default), kill the child if it does not exit in time; return its status."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(self.stop_timeout)
        except subprocess.TimeoutExpired:
            if self.dump_stacks:
                self.proc.send_signal(signal.SIGUSR1)   # run_node: every thread's stack to the log
                time.sleep(2)
            self.proc.kill()
            return self.proc.wait()

    def stop(self):
        """Interrupt the child (see ``interrupt``) and close its output file."""
        self.interrupt()
        if self.log is not None:
            self.log.close()


def stop_all(children):
    """Stop ``children`` one after the other (``Child.stop``), in the main thread.

    From now on Ctrl-C and SIGTERM kill the children still running instead of raising, so a second
    Ctrl-C ends the wait at once, not in a traceback.
    """
    def kill(signum, frame):
        for child in children:
            child.proc.kill()   # an exited one is left alone
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, kill)
    for child in children:
        child.stop()


def interrupt(signum, frame):
    """Turn a signal into KeyboardInterrupt, so that the children are stopped on the way out."""
    raise KeyboardInterrupt


def interrupt_on_signals():
    """Make Ctrl-C and SIGTERM raise KeyboardInterrupt, even if SIGINT came in ignored (background)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, interrupt)


def isolate():
    """Keep DDS discovery on this host, and on a domain of its own unless one is set."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))

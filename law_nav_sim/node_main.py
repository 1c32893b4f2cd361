"""One ``main`` for every law_nav node: spin until Ctrl-C or SIGTERM, then shut down cleanly."""
import faulthandler
import signal
import sys
import textwrap

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

# The longest a spin step waits for work. rclpy's signal handler wakes the executor and shuts the
# context down from another thread, in that order: a wait that starts in between is woken by
# nothing but the node's own work (none in an idle recorder: measured, 1 hang in 60 SIGINTs), so
# every wait ends after this long and the loop sees the context is gone.
WAKE = 0.5   # seconds
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def wants_help(args=None):
    """Whether the command line asks for ``-h`` or ``--help`` (before any ``--ros-args``)."""
    argv = list(sys.argv if args is None else args)[1:]
    if '--ros-args' in argv:
        argv = argv[:argv.index('--ros-args')]
    return '-h' in argv or '--help' in argv


def node_help(executable, about, parameters):
    """The ``--help`` text of a node: usage, ``about`` and every parameter with default and meaning.

    ``about`` is a docstring (its first paragraph is shown); ``parameters`` maps each name to
    (default, description).
    """
    lines = [f'usage: ros2 run law_nav {executable} [--ros-args -p NAME:=VALUE ...]', '',
             *textwrap.wrap(' '.join(about.split('\n\n')[0].replace('``', '').split()), 79),
             '', 'parameters (-p NAME:=VALUE):']
    for name, (default, meaning) in parameters.items():
        lines += [f'  {name} (default: {default!r})',
                  *textwrap.wrap(meaning, 79, initial_indent=' ' * 6, subsequent_indent=' ' * 6)]
    lines += ['', 'The node runs until Ctrl-C or SIGTERM. Its topics and services are documented in',
              'msg_docs/ (installed in share/law_nav/msg_docs).']
    return '\n'.join(lines)


def run_node(make_node, prog, errors=(), args=None, about='', parameters=None):
    """Initialise rclpy, build the node with ``make_node()`` and spin it; return the exit status.

    ``-h`` or ``--help`` prints the node's help (``about`` and ``parameters``, see ``node_help``)
    and returns 0 without starting anything. Ctrl-C and SIGTERM end the spin without a traceback
    (status 0), however many arrive and whenever: rclpy's handlers shut the context down and the
    Python-level ones only note the signal, so no KeyboardInterrupt can land in the teardown (or in
    a bag write). If ``make_node`` raises one of ``errors`` (bad parameters, say), print
    ``prog: reason`` to stderr and return 1.
    """
    if wants_help(args):
        print(node_help(prog, about, parameters() if callable(parameters) else parameters or {}))
        return 0
    faulthandler.register(signal.SIGUSR1, all_threads=True)   # kill -USR1: where is it stuck?
    received = []
    for sig in STOP_SIGNALS:      # before init: rclpy's handlers call these after theirs
        signal.signal(sig, lambda number, _: received.append(number))
    try:
        return init_and_spin(make_node, prog, errors, args, received)
    finally:                      # Python's finalization puts handlers back to SIG_DFL, not SIG_IGN
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)


def init_and_spin(make_node, prog, errors, args, received):
    """``run_node``'s part once the signal handlers are set; ``received`` lists the signals so far."""
    rclpy.init(args=args)
    if received:                  # a signal before rclpy's handlers were in place
        rclpy.try_shutdown()
        return 0
    try:
        node = make_node()
    except errors as e:
        print(f'{prog}: {e}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    except RCLError:              # a signal shut the context down while the node was built
        if rclpy.ok():
            raise
        return 0
    try:
        spin(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def spin(node):
    """Run ``node``'s callbacks until its context is shut down (Ctrl-C, SIGTERM), without a traceback.

    Unlike ``rclpy.spin``, no wait outlasts ``WAKE`` seconds, so a shutdown that wakes nothing
    (rclpy's signal handler, see ``WAKE``) still ends the spin.
    """
    executor = None
    try:
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        while node.context.ok():
            executor.spin_once(timeout_sec=WAKE)
    except ExternalShutdownException:
        pass
    except RCLError:              # a signal between two spin steps invalidates the context
        if node.context.ok():
            raise
    finally:
        if executor is not None:
            executor.shutdown(0)

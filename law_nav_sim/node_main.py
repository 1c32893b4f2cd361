"""One ``main`` for every law_nav node: spin until Ctrl-C or SIGTERM, then shut down cleanly."""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException


def run_node(make_node, prog, errors=(), args=None):
    """Initialise rclpy, build the node with ``make_node()`` and spin it; return the exit status.

    Ctrl-C and SIGTERM end the spin without a traceback (status 0). If ``make_node`` raises one
    of ``errors`` (bad parameters, say), print ``prog: reason`` to stderr and return 1.
    """
    rclpy.init(args=args)
    try:
        node = make_node()
    except errors as e:
        print(f'{prog}: {e}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0

"""The installed node executables: without ROS 2's Python packages, one line says what to install.

``setup.py`` points each node's console script (``ros2 run law_nav sim``, ``law-nav-sim``, ...) at
a function that imports the node's module only when it runs, so that a missing ``rclpy`` (a pip
install without the ``ros`` extra, or no ROS 2 sourced) ends in that line and status 1, not in a
``ModuleNotFoundError`` traceback.
"""
import importlib
import sys

INSTALL_ROS = ("install ROS 2 Jazzy's Python packages: pip install 'law_nav[ros]' (the Jazzy wheels "
               'from PyPI), or source a ROS 2 Jazzy install (source /opt/ros/jazzy/setup.bash)')
ROS_MODULES = ('rclpy', 'rpyutils', 'rosidl_runtime_py', 'rosidl_parser', 'ament_index_python',
               'builtin_interfaces', 'launch', 'launch_ros', 'rosbag2_py')


def is_ros(module):
    """Whether ``module`` (a dotted name) is one of ROS 2's Python packages or message packages."""
    root = (module or '').split('.')[0]
    return root in ROS_MODULES or root.endswith(('_msgs', '_srvs', '_interfaces'))


def missing_ros(prog, error):
    """The line for ``error`` (a ModuleNotFoundError of a ROS module) from ``prog``."""
    return f"{prog}: {error.name.split('.')[0]} is missing: {INSTALL_ROS}"


def run(module, prog):
    """Import ``module`` and return its ``main()``; one line and 1 if ROS 2 is not installed."""
    try:
        main = importlib.import_module(module).main
    except ModuleNotFoundError as e:
        if not is_ros(e.name):
            raise
        print(missing_ros(prog, e), file=sys.stderr)
        return 1
    return main()


def sim():
    """``ros2 run law_nav sim``."""
    return run('law_nav_sim.sim_node', 'sim')

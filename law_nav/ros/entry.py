"""The planner's and the recorder's executables (``law_nav_sim.entry``: no traceback without ROS 2)."""
from law_nav_sim.entry import run


def planner():
    """``ros2 run law_nav planner``."""
    return run('law_nav.ros.planner_node', 'planner')


def recorder():
    """``ros2 run law_nav recorder``."""
    return run('law_nav.ros.recorder_node', 'recorder')

"""``law-nav up``: start the sim and the planner and keep them running, as the launch file does.

``ros2 launch law_nav law_nav.launch.py`` needs the launch packages of a full Jazzy install; this
command starts the same two nodes, with the same arguments, from any law_nav install. Both run as
separate processes with their output on this terminal, on the environment's ROS_DOMAIN_ID, so
other terminals and programs reach them (publish on /instruction, read /outcome, RViz). Ctrl-C
or SIGTERM stops both (a second one while they stop kills them); if one of them exits, the other is
stopped too and the status is 1.
"""
import time

from law_nav.ros.processes import PLANNER, SIM, Child, sim_params, stop_all

POLL = 0.2   # seconds between checks that both nodes still run


def up(world, start, planner_params, show=print):
    """Run the sim and the planner until Ctrl-C, SIGTERM or one of them exits; return the status."""
    children = [Child('sim', SIM, sim_params(world, start), show=True),
                Child('planner', PLANNER, planner_params, show=True)]
    try:
        while True:
            for child in children:
                child.check()
            time.sleep(POLL)
    except KeyboardInterrupt:
        return 0
    except RuntimeError as e:
        show(f'{e}; stopping the other node')
        return 1
    finally:
        stop_all(children)

"""Start the law_nav stack: the sim and the planner (and RViz with rviz:=true).

    ros2 launch law_nav law_nav.launch.py world:=grid start:='[3, 5, 180]' decode:=beam rviz:=true

For a full Jazzy install (the launch packages are not on PyPI); `law-nav up` starts the same two
nodes with the same arguments where there is no ros2 launch. See msg_docs/README.md for topics.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

ARGUMENTS = [   # name, default, description (law-nav up takes the same, as --name)
    ('world', 'demo', 'world of the sim: demo, grid, jelly, l or a map file'),
    ('start', '[0, 0, 90]', 'start pose [x, y, heading] of the sim'),
    ('model', '', "planner model folder ('' is the installed models/default)"),
    ('decode', 'beam', 'planner decoding: beam or greedy'),
    ('autostart', 'true', 'configure and activate the planner at start-up (lifecycle)'),
    ('rviz', 'false', 'also start RViz with rviz/law_nav.rviz'),
]


def generate_launch_description():
    """The sim, the planner and (optionally) RViz, with the arguments above."""
    arg = LaunchConfiguration
    rviz_config = PathJoinSubstitution([FindPackageShare('law_nav'), 'rviz', 'law_nav.rviz'])
    return LaunchDescription([
        *[DeclareLaunchArgument(name, default_value=default, description=about)
          for name, default, about in ARGUMENTS],
        Node(package='law_nav', executable='sim', name='sim', output='screen',
             parameters=[{'world': arg('world'), 'start': arg('start')}]),   # values are YAML
        Node(package='law_nav', executable='planner', name='planner', output='screen',
             parameters=[{'model': arg('model'), 'decode': arg('decode'),
                          'autostart': arg('autostart')}]),
        Node(package='rviz2', executable='rviz2', name='rviz2', arguments=['-d', rviz_config],
             condition=IfCondition(arg('rviz'))),
    ])

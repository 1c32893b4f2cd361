"""ament_python package law_nav: the planner (law_nav) and the SAIL simulator (law_nav_sim)."""
import sys
from glob import glob

from setuptools import setup

PACKAGE = 'law_nav'
NODES = {'sim': 'law_nav_sim.entry:sim', 'planner': 'law_nav.ros.entry:planner',
         'recorder': 'law_nav.ros.entry:recorder'}   # each says what to install if ROS 2 is missing
# colcon runs `setup.py install` (or `develop`), and setup.cfg puts the scripts into lib/law_nav/,
# where `ros2 run law_nav sim` looks. pip builds a wheel instead, whose scripts land in the
# environment's bin/: there the nodes get names that cannot clash with other programs.
ROS_LAYOUT = bool({'install', 'develop'} & set(sys.argv[1:]))
# What the code imports, by PyPI name (requirements.txt pins the exact versions of the venv).
# rclpy and the message packages come from the ROS 2 install; without one, the `ros` extra
# brings the Jazzy wheels from PyPI. torch is pinned as in requirements.txt (2.13.0: the CPU build
# here; a newer one pulls CUDA wheels of several GB).
REQUIRES = ['torch==2.13.0', 'numpy>=2', 'rosbags>=0.11', 'mcap>=1.1', 'ruamel.yaml>=0.18', 'tqdm>=4.66',
            'matplotlib>=3.8']
ROS_WHEELS = ['ros-jazzy-rclpy[fastrtps]', 'ros-jazzy-std-msgs', 'ros-jazzy-common-interfaces',
              'ros-jazzy-std-srvs']


def tree(folder, pattern='*'):
    """Return the files under ``folder`` matching ``pattern`` (data_files helper)."""
    return [f for f in glob(f'{folder}/**/{pattern}', recursive=True) if '.' in f.split('/')[-1]]


def model_files():
    """Group the shipped model files by folder, for data_files under share/law_nav/models.

    The Table 2 ablations (models/ablations/) are analysis, not models to run: they are not installed.
    """
    groups = {}
    for f in (f for f in tree('models') if not f.startswith('models/ablations/')):
        groups.setdefault(f'share/{PACKAGE}/' + f.rsplit('/', 1)[0], []).append(f)
    return sorted(groups.items())


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=['law_nav', 'law_nav.cli', 'law_nav.planner', 'law_nav.report', 'law_nav.ros', 'law_nav_sim'],
    package_data={'law_nav_sim': ['worlds/*.xml', 'worlds/*.md']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/msg_docs', tree('msg_docs')),
        ('share/' + PACKAGE + '/rviz', ['rviz/law_nav.rviz']),
        ('share/' + PACKAGE + '/launch', ['launch/law_nav.launch.py']),
    ] + model_files(),
    install_requires=['setuptools'] + REQUIRES,
    extras_require={'ros': ROS_WHEELS, 'test': ['pytest', 'hypothesis', 'mcap-ros2-support']},
    zip_safe=True,
    maintainer='law_nav developers',
    maintainer_email='law_nav@example.com',
    description='Listen, Attend, and Walk route-instruction following as ROS 2 nodes.',
    license='MIT',
    entry_points={
        'console_scripts': [
            f'{name if ROS_LAYOUT else "law-nav-" + name} = {target}'
            for name, target in NODES.items()] + ['law-nav = law_nav.cli:main'],
    },
)

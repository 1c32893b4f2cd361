"""ament_python package law_nav: the planner (law_nav) and the SAIL simulator (law_nav_sim)."""
from glob import glob

from setuptools import setup

PACKAGE = 'law_nav'


def tree(folder, pattern='*'):
    """Return the files under ``folder`` matching ``pattern`` (data_files helper)."""
    return [f for f in glob(f'{folder}/**/{pattern}', recursive=True) if '.' in f.split('/')[-1]]


def model_files():
    """Group the shipped model files by folder, for data_files under share/law_nav/models."""
    groups = {}
    for f in tree('models'):
        groups.setdefault(f'share/{PACKAGE}/' + f.rsplit('/', 1)[0], []).append(f)
    return sorted(groups.items())


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=['law_nav', 'law_nav_sim'],
    package_data={'law_nav_sim': ['worlds/*.xml', 'worlds/*.md']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/msg_docs', tree('msg_docs')),
    ] + model_files(),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='law_nav developers',
    maintainer_email='law_nav@example.com',
    description='Listen, Attend, and Walk route-instruction following as ROS 2 nodes.',
    license='MIT',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'sim = law_nav_sim.sim_node:main',
            'planner = law_nav.planner_node:main',
            'recorder = law_nav.recorder_node:main',
            'law-nav = law_nav.cli:main',
        ],
    },
)

"""The package installs the way users consume it: colcon build + ros2 run, and pip install."""
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from conftest import REPO
from helpers.processes import copy_source, run, sim_process

from law_nav_sim.client import connect

ROS_RUN = ("from ament_index_python.packages import get_package_prefix as p; "
           "print(p('law_nav') + '/lib/law_nav/sim')")   # how `ros2 run law_nav sim` resolves
WHERE = 'import law_nav_sim; print(law_nav_sim.__file__)'
TYPED = 'import law_nav_interfaces.action as a; print(a.__file__, a.FollowInstruction.Goal().id == "")'


def assert_sim_serves(command, env):
    with sim_process(command=command, env=env) as sim:
        with connect('law_nav_packaging') as client:
            assert client.observation['result'] == 'reset'
            assert client.act('forward')['pose'] == {'x': 1, 'y': 0, 'heading': 90}
        assert sim.interrupt() == 0 and 'Traceback' not in sim.output()


NODES = ('sim', 'planner', 'recorder')


def assert_answers_help(executable, env=None):
    """``executable --help`` prints its usage and parameters and exits 0, starting nothing."""
    done = subprocess.run([str(executable), '--help'], capture_output=True, text=True, timeout=60,
                          env=env)
    assert done.returncode == 0 and done.stderr == '', done.stderr
    assert done.stdout.startswith('usage: ') and 'parameters' in done.stdout, done.stdout


def test_colcon_build_and_ros2_run_resolution(tmp_path):
    copy_source(tmp_path / 'src' / 'law_nav')   # and the interface package beside it (interfaces.md)
    shutil.copytree(REPO / 'law_nav_interfaces', tmp_path / 'src' / 'law_nav_interfaces')
    built = subprocess.run([str(Path(sys.prefix) / 'bin' / 'colcon'), 'build', '--base-paths',
                            'src'], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert built.returncode == 0, built.stdout + built.stderr
    assert 'tests_require' not in built.stdout + built.stderr
    assert 'Finished <<< law_nav_interfaces' in built.stdout
    install = tmp_path / 'install'
    for name in NODES + ('law-nav',):
        assert (install / 'law_nav' / 'lib' / 'law_nav' / name).is_file(), name
    assert (install / 'law_nav' / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'law_nav').is_file()
    for data in ('msg_docs/README.md', 'rviz/law_nav.rviz', 'launch/law_nav.launch.py'):
        assert (install / 'law_nav' / 'share' / 'law_nav' / data).is_file(), data
    python = sys.executable
    sourced = run(['bash', '-c', f'source install/setup.bash && {python} -c "{ROS_RUN}" && '
                   f"{python} -c '{WHERE}' && {python} -c '{TYPED}' && env -0"], cwd=tmp_path)
    executable, module, typed, env = sourced.split('\n', 3)
    assert executable == str(install / 'law_nav' / 'lib' / 'law_nav' / 'sim')
    assert module.startswith(str(install))
    assert typed.startswith(str(install / 'law_nav_interfaces')) and typed.endswith(' True')
    env = dict(kv.split('=', 1) for kv in env.split('\0') if '=' in kv)
    for name in NODES:
        assert_answers_help(install / 'law_nav' / 'lib' / 'law_nav' / name, env)
    assert_sim_serves([executable], env)


def test_pip_install_into_a_fresh_venv(tmp_path):
    source = copy_source(tmp_path / 'src')
    venv = tmp_path / 'venv'
    run([sys.executable, '-m', 'venv', '--without-pip', str(venv)])
    python = venv / 'bin' / 'python'
    site = Path(run([str(python), '-c', 'import sysconfig; print(sysconfig.get_paths()["purelib"])'
                     ]).strip())
    # reuse this venv's packages (pip, setuptools, rclpy); addsitedir runs the ROS wheels' .pth
    (site / 'main_venv.pth').write_text(
        f'import site; site.addsitedir({sysconfig.get_paths()["purelib"]!r})\n')
    run([str(python), '-m', 'pip', 'install', '-q', '--disable-pip-version-check', '--no-deps',
         '--no-build-isolation', '.'], cwd=source)
    for path in ('bin/law-nav-sim', 'bin/law-nav-planner', 'bin/law-nav-recorder', 'bin/law-nav',
                 'share/law_nav/package.xml', 'share/law_nav/msg_docs/README.md',
                 'share/law_nav/rviz/law_nav.rviz', 'share/law_nav/launch/law_nav.launch.py',
                 'share/ament_index/resource_index/packages/law_nav'):
        assert (venv / path).is_file(), path
    for generic in NODES:   # names other packages use too stay out of bin/
        assert not (venv / 'bin' / generic).exists(), generic
    requires = run([str(python), '-c', 'import importlib.metadata as m, sys; '   # this venv's copy
                    'print(*next(m.distributions(name="law_nav", path=[sys.argv[1]])).requires, sep="\\n")',
                    str(site)]).split('\n')
    for needed in ('torch', 'numpy', 'rosbags', 'mcap', 'ruamel.yaml', 'tqdm'):
        assert any(r.startswith(needed) for r in requires), (needed, requires)
    assert 'torch==2.13.0' in requires   # as requirements.txt: not a newer (CUDA) build
    installed = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}   # the venv's copy only
    env = dict(installed, AMENT_PREFIX_PATH=str(venv))
    assert run([str(python), '-c', ROS_RUN], env=env).strip() == str(venv / 'lib/law_nav/sim')
    assert run([str(python), '-c', WHERE], cwd=tmp_path, env=installed).startswith(str(site))
    assert 'replay' in run([str(venv / 'bin' / 'law-nav'), '--help'], env=installed)
    for name in NODES:
        assert_answers_help(venv / 'bin' / f'law-nav-{name}', env)
    assert_sim_serves([str(venv / 'bin' / 'law-nav-sim')], env)

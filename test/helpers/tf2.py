"""tf2_msgs for the /tf tests: the PyPI wheels have none, so a TFMessage-only one is built once.

It is the package ``msg_docs/tf.md`` describes: tf2_msgs with Jazzy's ``msg/TFMessage.msg``,
built by colcon in a temporary workspace against this venv (law_nav_interfaces' CMake helper drops
the wheels' missing include directories). Nodes run with ``env()`` see it as installed.
"""
import os
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

from conftest import REPO

PACKAGE_XML = """<?xml version="1.0"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>TFMessage only, as Jazzy's tf2_msgs defines it (law_nav's /tf tests)</description>
  <maintainer email="law_nav@example.com">law_nav developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
"""
CMAKE_LISTS = f"""cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
include({REPO / 'law_nav_interfaces' / 'cmake' / 'drop_missing_include_dirs.cmake'})
rosidl_generate_interfaces(${{PROJECT_NAME}} "msg/TFMessage.msg" DEPENDENCIES geometry_msgs)
drop_missing_include_dirs()
ament_export_dependencies(rosidl_default_runtime)
ament_package()
"""
TF_MESSAGE = 'geometry_msgs/TransformStamped[] transforms\n'   # Jazzy's tf2_msgs/msg/TFMessage.msg


@lru_cache(maxsize=None)
def install():
    """Build the package once per test process; return its install prefix."""
    workspace = Path(tempfile.mkdtemp(prefix='law_nav_tf2_msgs_'))
    source = workspace / 'src' / 'tf2_msgs'
    (source / 'msg').mkdir(parents=True)
    (source / 'package.xml').write_text(PACKAGE_XML)
    (source / 'CMakeLists.txt').write_text(CMAKE_LISTS)
    (source / 'msg' / 'TFMessage.msg').write_text(TF_MESSAGE)
    built = subprocess.run([str(Path(sys.prefix) / 'bin' / 'colcon'), 'build', '--base-paths', 'src',
                            '--cmake-args', '-DBUILD_TESTING=OFF'],
                           cwd=workspace, capture_output=True, text=True, timeout=600,
                           env=dict(os.environ, CMAKE_PREFIX_PATH=sys.prefix))
    assert built.returncode == 0, built.stdout + built.stderr
    return workspace / 'install' / 'tf2_msgs'


def env():
    """The environment of a node that sees the built tf2_msgs as installed."""
    prefix = install()
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / 'site-packages'
    ahead = {'PYTHONPATH': site, 'LD_LIBRARY_PATH': prefix / 'lib', 'AMENT_PREFIX_PATH': prefix}
    return dict(os.environ, **{name: os.pathsep.join(filter(None, [str(path), os.environ.get(name)]))
                               for name, path in ahead.items()})

"""Every ``law-nav`` command's --help: each option has a description and shows its default."""
import argparse
import importlib
import os
import subprocess
import sys

import pytest
from conftest import REPO
from helpers.processes import LAW_NAV

from law_nav import cli
from law_nav.options import HelpFormatter

FLAGS = (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._HelpAction,
         argparse._VersionAction)


class Captured(Exception):
    """Raised by parse_args instead of parsing: carries the parser a command built."""


def parser_of(command, monkeypatch):
    """The ArgumentParser that ``law-nav <command>`` builds (it is stopped before parsing)."""
    def capture(self, args=None, namespace=None):
        raise Captured(self)
    monkeypatch.setattr(argparse.ArgumentParser, 'parse_args', capture)
    module = importlib.import_module(cli.COMMANDS[command][0])
    with pytest.raises(Captured) as caught:
        module.main([], prog=f'law-nav {command}')
    return caught.value.args[0]


@pytest.mark.parametrize('command', sorted(cli.COMMANDS))
def test_every_option_has_a_description_and_shows_its_default(command, monkeypatch):
    parser = parser_of(command, monkeypatch)
    assert issubclass(parser.formatter_class, HelpFormatter), command
    formatter = parser._get_formatter()
    missing = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        text = formatter._expand_help(action) if action.help else ''
        if not text or not (isinstance(action, FLAGS) or action.required or 'default' in text):
            missing.append(f'{"/".join(action.option_strings) or action.dest}: {text!r}')
    assert not missing, f'law-nav {command}: ' + '; '.join(missing)
    assert parser.format_help()   # every help string formats


def test_help_shows_no_rest_code_marks(monkeypatch):
    """The descriptions are module docstrings, with ``code`` in reST: --help shows it plainly."""
    parsers = {command: parser_of(command, monkeypatch) for command in cli.COMMANDS}
    assert any('``' in (p.description or '') for p in parsers.values())   # there are marks to drop
    for command, parser in parsers.items():
        text = parser.format_help()
        assert '``' not in text, command
    assert 'ros2 launch law_nav law_nav.launch.py needs the launch packages' in parsers['up'].format_help()


WITHOUT_ROS = ('import sys; sys.modules["rclpy"] = None   # as if ROS 2 were not installed\n'
               'from {module} import {function}; sys.argv = ["{prog}", "--help"]\n'
               'sys.exit({function}({args}))')


@pytest.mark.parametrize('module, function, args, prog', [
    ('law_nav.cli', 'main', "['demo', '--help']", 'law-nav demo'),
    ('law_nav_sim.entry', 'sim', '', 'sim'),
    ('law_nav.ros.entry', 'planner', '', 'planner'),
    ('law_nav.ros.entry', 'recorder', '', 'recorder'),
])
def test_without_ros_a_command_says_what_to_install_in_one_line(module, function, args, prog):
    done = subprocess.run([sys.executable, '-c', WITHOUT_ROS.format(module=module, function=function,
                                                                     args=args, prog=prog)],
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 1, done.stderr
    assert done.stderr.splitlines() == [f"{prog}: rclpy is missing: install ROS 2 Jazzy's Python "
                                        "packages: pip install 'law_nav[ros]' (the Jazzy wheels from "
                                        'PyPI), or source a ROS 2 Jazzy install (source '
                                        '/opt/ros/jazzy/setup.bash)'], done.stderr


@pytest.mark.parametrize('verb', ['demo', 'up'])
@pytest.mark.parametrize('folder, reason', [('/nonexistent', 'model folder /nonexistent does not exist'),
                                            ('test', 'no member-*.pt model files in test')])
def test_a_bad_model_is_refused_before_any_node_starts(verb, folder, reason):
    done = subprocess.run(LAW_NAV + [verb, '--model', folder], capture_output=True, text=True, timeout=60,
                          cwd=REPO)
    assert (done.returncode, done.stdout, done.stderr) == (1, '', f'law-nav {verb}: {reason}\n')


@pytest.mark.parametrize('args', [['--help'], ['corpus', 'check']])
def test_a_reader_that_left_ends_the_command_without_a_traceback(args):
    """``law-nav corpus check | head``: stdout's reader gone before the output is written."""
    read, write = os.pipe()
    os.close(read)                       # every write to the pipe now fails with EPIPE
    done = subprocess.run(LAW_NAV + args, stdout=write, stderr=subprocess.PIPE, text=True, timeout=120)
    os.close(write)
    assert done.returncode == 1
    assert done.stderr == ''

"""Every ``law-nav`` command's --help: each option has a description and shows its default."""
import argparse
import importlib

import pytest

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

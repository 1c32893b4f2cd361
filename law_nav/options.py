"""What every ``law-nav`` command's options share: help that shows each option's default."""
import argparse

NOT_SHOWN = (None, False, argparse.SUPPRESS)   # defaults that mean "off" or "see the help"


def numbers(text):
    """Parse comma-separated whole numbers: '1,5,10' -> (1, 5, 10)."""
    try:
        return tuple(int(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected comma-separated whole numbers, not {text!r}') from None


def models_and_task(parser):
    """Add --models (per-map model folders) and --task (single or multi): evaluate and record."""
    parser.add_argument('--models', required=True, help='folder of per-map model folders')
    parser.add_argument('--task', choices=('single', 'multi'), default='single',
                        help='single sentences or whole paragraphs')


def parse_fold_args(parser, argv):
    """Parse ``argv`` of a command that takes a fold: --held-out is required but for --protocol default."""
    args = parser.parse_args(argv)
    if args.protocol != 'default' and args.held_out is None:
        parser.error(f'--held-out is required for --protocol {args.protocol}')
    return args


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keep the description's line breaks; end an option's help with its default.

    An option whose help already speaks of its default, a flag (default off), a required option
    and one whose default is None (its help says what happens then) are shown as written. The
    reST code marks (double back-ticks) of the docstrings the descriptions come from are dropped.
    """

    def format_help(self):
        """The help text, code marks dropped."""
        return super().format_help().replace('``', '')

    def _get_help_string(self, action):
        text = action.help or ''
        if 'default' in text or action.required or any(action.default is v for v in NOT_SHOWN):
            return text
        return f'{text} (default: %(default)s)'


def weight(text):
    """Parse --speaker-weight: a number in [0, 1], 'auto' or 'sweep'."""
    if text in ('auto', 'sweep'):
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], 'auto' or 'sweep', not {text!r}") \
            from None
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f'expected a number in [0, 1], not {value}')
    return value

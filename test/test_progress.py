"""Progress bars: drawn on a terminal only; --json output and redirected logs stay clean."""
import fcntl
import json
import os
import pty
import struct
import subprocess
import termios
import threading

from conftest import REPO, needs_corpus
from helpers.bags import DEMO_EPISODES, write_episodes
from helpers.processes import LAW_NAV

from law_nav import progress


def run(args, terminal):
    """Run a law-nav command with stdout piped and stderr on a pty (``terminal``) or a pipe;
    return (exit status, stdout, stderr)."""
    if not terminal:
        done = subprocess.run(LAW_NAV + args, capture_output=True, text=True, timeout=600, cwd=REPO)
        return done.returncode, done.stdout, done.stderr
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack('HHHH', 24, 100, 0, 0))   # 100 columns
    proc = subprocess.Popen(LAW_NAV + args, stdout=subprocess.PIPE, stderr=slave, cwd=REPO)
    os.close(slave)
    chunks = []

    def drain():
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:   # EIO: the child closed the terminal
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=drain)
    reader.start()
    out, _ = proc.communicate(timeout=600)
    reader.join(60)
    os.close(master)
    return proc.returncode, out.decode(), b''.join(chunks).decode(errors='replace')


def test_no_bar_where_nobody_watches():
    assert not progress.shown()   # pytest's stderr is not a terminal
    assert list(progress.bar(range(3), 'quiet')) == [0, 1, 2]


@needs_corpus
def test_train_and_evaluate_draw_bars_on_a_terminal_only(tmp_path):
    model = tmp_path / 'tiny'
    train = ['train', '--protocol', 'vdev', '--held-out', 'l', '--members', '1', '--epochs', '1',
             '--hidden', '8', '--emb', '8', '--limit', '40', '--no-mirror', '--out', str(model)]
    evaluate = ['evaluate', '--models', str(model), '--map', 'l', '--limit', '5', '--json']
    for args in (train, evaluate):
        status, out, err = run(args, terminal=True)
        assert status == 0, err
        assert '%|' in err and '\r' in err, err   # a tqdm bar, redrawn in place
        json.loads(out)   # stdout is exactly one JSON object
        status, out, err = run(args, terminal=False)
        assert status == 0, err
        assert '%|' not in err and '\r' not in err, err
        json.loads(out)
        if args is train:
            assert err.startswith('epoch 1 loss ')   # the line per epoch stays in logs


def test_draw_bag_draws_a_bar_of_its_pictures_on_a_terminal_only(tmp_path):
    write_episodes(tmp_path / 'run', DEMO_EPISODES)
    args = ['draw', '--bag', str(tmp_path / 'run'), '--out', str(tmp_path / 'pictures')]
    for terminal in (True, False):
        status, out, err = run(args, terminal)
        assert status == 0 and out.startswith('wrote 2 pictures'), err
        assert ('pictures: ' in err and '%|' in err) if terminal else err == '', err

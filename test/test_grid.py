"""``law-nav grid``: jobs as Ray tasks on a local Ray; a killed worker's job runs again, a done job never."""
import contextlib
import io
import json
import os
import signal
import threading
import time
from pathlib import Path

from conftest import needs_corpus

from law_nav import cli, train
from law_nav.grid import grid_jobs, record, run_grid
from law_nav.train_command import fold_folders

TINY = ('--members', '1', '--epochs', '1', '--hidden', '4', '--emb', '4', '--no-mirror')


def test_every_job_size_lays_the_folds_out_alike():
    recipes, seeds = ('full', 'no-encoder'), (0, 1)
    expected = {f'{r}/seed-{s}/{m}' for r in recipes for s in seeds for m in ('grid', 'jelly', 'l')}
    for per, count in (('recipe', 2), ('seed', 4), ('fold', 12)):
        jobs = grid_jobs(recipes, seeds, per=per, decodes=('greedy',), speakers=True)
        parsed = {j.folder: train.options().parse_args(j.argv) for j in jobs if j.verb == 'train'}
        written = {folder: {str(f) for f in fold_folders(args).values()} for folder, args in parsed.items()}
        assert len(parsed) == count and set().union(*written.values()) == expected
        assert {a.encoder for folder, a in parsed.items() if folder.startswith('no-encoder')} == {'none'}
        evaluations = [j for j in jobs if j.verb == 'evaluate']
        assert [j.folder for j in evaluations] == [f'{r}/seed-{s}/evaluate-greedy'
                                                   for r in recipes for s in seeds]
        for j in evaluations:      # each waits for the training jobs that write its models
            models = j.argv[j.argv.index('--models') + 1]
            assert set().union(*(written[a] for a in j.after)) >= {f for f in expected
                                                                   if f.startswith(models + '/')}
        assert sum(j.verb == 'train-speaker' for j in jobs) == 6


def kill_worker_when(path, cwd, out, found):
    """Kill (SIGKILL) the Ray worker of the train job ``--out out`` (run in ``cwd``) once ``path`` exists."""
    deadline = time.time() + 300
    while time.time() < deadline and not found:
        if path.exists():
            for pid in filter(str.isdigit, os.listdir('/proc')):
                try:
                    words = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
                    here = os.readlink(f'/proc/{pid}/cwd')
                    parent = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[1]
                    worker = Path(f'/proc/{parent}/cmdline').read_bytes()
                except OSError:
                    continue
                if b'law_nav.cli' in words and b'train' in words and out.encode() in words and \
                        here == str(cwd) and b'ray' in worker:
                    os.kill(int(parent), signal.SIGKILL)
                    found.append(int(parent))
                    return
        time.sleep(0.05)


@needs_corpus
def test_a_tiny_grid_survives_a_killed_worker_and_never_reruns_a_done_job(tmp_path):
    jobs = grid_jobs(('full', 'no-aligner'), train=TINY, decodes=('greedy',), limit=8)
    killed = []
    killer = threading.Thread(target=kill_worker_when,
                              args=(tmp_path / 'full' / 'l', tmp_path, 'full', killed))
    killer.start()
    statuses = run_grid(jobs, tmp_path, cpus=2)
    killer.join()
    assert killed and statuses == {'full': 'done', 'full/evaluate-greedy': 'done', 'no-aligner': 'done',
                                   'no-aligner/evaluate-greedy': 'done'}
    assert record(tmp_path / 'full')['attempts'] == 2                # run again after its worker died
    assert record(tmp_path / 'no-aligner')['attempts'] == 1
    assert (tmp_path / 'full' / 'job.log').read_text().count('--- attempt') == 2
    for recipe in ('full', 'no-aligner'):
        for name in ('grid', 'jelly', 'l'):
            fold = json.loads((tmp_path / recipe / name / 'fold.json').read_text())
            assert fold['options']['held_out'] == name and len(fold['members']) == 1
            assert (tmp_path / recipe / name / 'member-00.pt').exists()
        scores = json.loads((tmp_path / recipe / 'evaluate-greedy' / 'job.out').read_text())
        assert scores                                                 # evaluate's JSON, after training
    assert json.loads((tmp_path / 'no-aligner' / 'l' / 'fold.json').read_text())['options']['aligner'] == \
        'none'
    files = {p: p.stat().st_mtime_ns for p in tmp_path.rglob('*') if p.is_file()}
    # run again, through the command line: every job is done, nothing runs (Ray is not even started)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):         # (Ray replaced sys.stdout, which capsys had)
        assert cli.main(['grid', '--out', str(tmp_path), '--recipes', 'full,no-aligner', '--evaluate',
                         'greedy', '--limit', '8', '--', *TINY]) == 0
    assert json.loads(printed.getvalue()) == statuses
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob('*') if p.is_file()} == files

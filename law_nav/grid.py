"""``law-nav grid``: a grid of ``law-nav`` jobs (train, train-speaker, evaluate) run as Ray tasks.

A job is one ``law-nav`` command line with its own folder (its ``--out``, or for evaluate a folder of
its own), which the command writes as it does when run by hand; beside what it writes, the grid
keeps ``job.json`` (the command, its attempts, its status), ``job.log`` (the command's stderr) and
``job.out`` (its stdout). Each task runs its command as a child process that dies with the task's
worker, so a worker that dies kills its job, and Ray runs the task again (``RETRIES``) from the
start. A job whose ``job.json`` says ``done`` is never run again: running a grid again resumes it.
Jobs that read another job's folders (evaluate after train) wait for it.

Ray runs in this process (``ray.init``: nothing to set up) unless an address is given
(``ray://HOST:10001``, or ``RAY_ADDRESS``): then the jobs run on that cluster, whose machines must
see the grid's folder and the corpus at the same paths (msg_docs/hosts.md).
"""
import ctypes
import json
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from law_nav.ablations import ABLATIONS, FULL
from law_nav.corpus import MAPS

JOB_FILE = 'job.json'
RETRIES = 3                     # how many times Ray runs a task again whose worker died
RECIPES = {a.key: a.switches for a in ABLATIONS}   # the full model and the Table 2 ablations
PER = ('recipe', 'seed', 'fold')


@dataclass(frozen=True)
class Job:
    """One ``law-nav`` command of the grid: ``verb`` and its options; ``folder`` relative to the grid.

    ``after``: the folders of the jobs whose output it reads.
    """

    folder: str
    verb: str
    argv: tuple
    after: tuple = ()


def grid_jobs(recipes=(FULL,), seeds=(0,), maps=MAPS, per='seed', train=(), speakers=False,
              decodes=(), limit=None):
    """The jobs of a vDev grid: each recipe's folds and seeds, their speakers, their evaluations.

    A recipe is the full model or a Table 2 ablation (``law_nav.ablations``); ``train`` are more
    ``law-nav train`` options for every recipe. Folds land in ``<recipe>[/seed-<S>]/<map>`` (the
    seed level only with several seeds), trained ``per`` recipe (all its folds and seeds as one
    batched model), seed (its three folds as one) or fold. Speakers (``speakers``) in
    ``speaker[/seed-<S>]/<map>``; evaluations of each recipe and seed (``decodes``: greedy, beam)
    in ``<recipe>[/seed-<S>]/evaluate-<decode>``, their scores in ``job.out``.
    """
    if per not in PER:
        raise ValueError(f'unknown job size {per!r}; use one of {PER}')
    limited = ('--limit', str(limit)) if limit else ()
    several = len(seeds) > 1

    def place(*parts):
        return '/'.join(p for p in parts if p)

    def seed_dir(seed):
        return f'seed-{seed}' if several else ''
    jobs = []
    for recipe in recipes:
        switches = tuple(w for k, v in RECIPES[recipe] for w in (f'--{k.replace("_", "-")}', str(v)))
        common = ('--protocol', 'vdev', *switches, *train, *limited, '--threads', '1', '--quiet')
        if per == 'recipe':
            chosen = ('--seeds', ','.join(map(str, seeds))) if several else ('--seed', str(seeds[0]))
            jobs.append(Job(recipe, 'train', (*common, '--held-out', 'all', *chosen, '--out', recipe)))
        for seed in seeds:
            if per == 'seed':
                out = place(recipe, seed_dir(seed))
                jobs.append(Job(out, 'train', (*common, '--held-out', 'all', '--seed', str(seed),
                                               '--out', out)))
            if per == 'fold':
                jobs += [Job(place(recipe, seed_dir(seed), name), 'train',
                             (*common, '--held-out', name, '--seed', str(seed),
                              '--out', place(recipe, seed_dir(seed), name))) for name in maps]
            models = place(recipe, seed_dir(seed))
            trained = tuple(j.folder for j in jobs if j.verb == 'train' and nested(j.folder, models))
            for decode in decodes:
                jobs.append(Job(place(recipe, seed_dir(seed), f'evaluate-{decode}'), 'evaluate',
                                ('--models', place(recipe, seed_dir(seed)), '--task', 'single',
                                 '--decode', decode, *(f'--map={m}' for m in maps if maps != MAPS), *limited,
                                 '--threads', '1', '--json'), trained))
    for seed in seeds if speakers else ():
        for name in maps:
            out = place('speaker', seed_dir(seed), name)
            jobs.append(Job(out, 'train-speaker', ('--protocol', 'vdev', '--held-out', name, '--seed',
                                                   str(seed), *limited, '--threads', '1', '--quiet',
                                                   '--out', out)))
    return jobs


def nested(a, b):
    """Whether folder ``a`` is ``b``, or one holds the other (relative paths with '/')."""
    return a == b or a.startswith(b + '/') or b.startswith(a + '/')


def record(folder):
    """A job folder's ``job.json`` ({} if it has none)."""
    path = Path(folder) / JOB_FILE
    return json.loads(path.read_text()) if path.exists() else {}


def done(folder):
    """Whether the job of ``folder`` has finished (its ``job.json`` says so)."""
    return record(folder).get('status') == 'done'


def write_record(folder, **fields):
    """Update the job folder's ``job.json`` with ``fields``."""
    path = Path(folder) / JOB_FILE
    tmp = path.with_suffix('.tmp')
    tmp.write_text(json.dumps({**record(folder), **fields}, indent=1) + '\n')
    tmp.replace(path)


def die_with_parent():
    """In a child process: be killed when the process that started it dies (Linux prctl)."""
    ctypes.CDLL(None).prctl(1, signal.SIGKILL)     # PR_SET_PDEATHSIG


def run_job(job, root, *waited):
    """Run ``job``'s command in its folder under ``root``; its ``job.json`` status ('done' or 'failed').

    ``waited``: the statuses of the jobs it comes after; if one did not finish, neither does it.
    Paths in the command are relative to ``root``, where it runs.
    """
    folder = Path(root) / job.folder
    folder.mkdir(parents=True, exist_ok=True)
    if done(folder):
        return 'done'
    command = [sys.executable, '-m', 'law_nav.cli', job.verb, *job.argv]
    attempt = record(folder).get('attempts', 0) + 1
    write_record(folder, command=['law-nav', job.verb, *job.argv], status='running', attempts=attempt,
                 host=socket.gethostname(), pid=os.getpid(), started=time.time())
    if any(status != 'done' for status in waited):
        write_record(folder, status='failed', reason='a job it comes after did not finish')
        return 'failed'
    t0 = time.time()
    with open(folder / 'job.log', 'a') as log, open(folder / 'job.out', 'w') as out:
        log.write(f'--- attempt {attempt} on {socket.gethostname()}: '
                  f'law-nav {job.verb} {" ".join(job.argv)}\n')
        log.flush()
        status = subprocess.run(command, cwd=root, stdout=out, stderr=log, stdin=subprocess.DEVNULL,
                                preexec_fn=die_with_parent).returncode
    write_record(folder, status='done' if status == 0 else 'failed', exit_status=status,
                 seconds=time.time() - t0)
    return 'done' if status == 0 else 'failed'


def start_ray(address=None, cpus=None, tries=3):
    """Connect to the cluster at ``address`` (or $RAY_ADDRESS), else start a small Ray in this process.

    Ray gives its own processes 30 s to start; on a busy machine they may need longer, so a local
    start is tried ``tries`` times.
    """
    import ray
    address = address or os.environ.get('RAY_ADDRESS')
    if address:
        return ray.init(address=address, log_to_driver=False)
    for attempt in range(tries):
        try:
            return ray.init(num_cpus=cpus or os.cpu_count(), include_dashboard=False, log_to_driver=False,
                            object_store_memory=80 * 2 ** 20)
        except Exception as e:          # "The current node timed out during startup" is a bare Exception
            ray.shutdown()
            if attempt == tries - 1 or 'timed out' not in str(e):
                raise


def run_grid(jobs, root, address=None, cpus=None, report=None):
    """Run ``jobs`` under folder ``root`` as Ray tasks (one CPU each); return {folder: status}.

    Finished jobs are skipped (without one to run, Ray is not started); the others are submitted
    with the jobs they come after as arguments, so that Ray runs them after those. Ray is started
    here (``start_ray``) and shut down at the end; ``report(folder, status)`` is called as each
    job ends.
    """
    root = Path(root).resolve()
    statuses = {job.folder: 'done' for job in jobs if done(root / job.folder)}
    if len(statuses) == len(jobs):
        return statuses
    import ray
    start_ray(address, cpus)
    try:
        task = ray.remote(num_cpus=1, max_retries=RETRIES)(run_job)
        refs = {}
        for job in jobs:
            if job.folder in statuses:
                continue
            waited = [refs[f] for f in job.after if f in refs]
            refs[job.folder] = task.remote(job, str(root), *waited)
        pending = {ref: folder for folder, ref in refs.items()}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            folder = pending.pop(ready[0])
            try:
                statuses[folder] = ray.get(ready[0])
            except ray.exceptions.RayError as e:       # out of retries
                write_record(root / folder, status='failed', reason=f'{type(e).__name__}: {e}'[:2000])
                statuses[folder] = 'failed'
            if report is not None:
                report(folder, statuses[folder])
    finally:
        ray.shutdown()
    return {job.folder: statuses[job.folder] for job in jobs}

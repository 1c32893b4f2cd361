"""Reliability runs through the real processes: soak, burst and faults (``law-nav soak``).

The sim and the planner run as child processes (``law_nav.ros.processes.Child``) and this process is a
plain rclpy client (``PlannerClient``) that counts every outcome by id, so "exactly one outcome
per instruction" is checked, not assumed. Each run returns a dict of measured figures;
``markdown`` turns them into ``docs/RELIABILITY.md``.

- ``soak``: N instructions, corpus sentences and paragraphs of one map with a share of garbage,
  one at a time; resident memory, open file descriptors and threads of both processes, and the
  planner's step latency as the client sees it (an observation arriving to the next action
  arriving), first vs last tenth of the run.
- ``burst``: N instructions published as fast as possible, under each busy policy; every one gets
  one outcome, the queue behaves as documented, and the planner serves normally afterwards.
- ``faults``: kill -9 and restart the sim mid-episode, the planner mid-queue, and ``law-nav
  record`` at a random point (then ``--resume`` until the bag is complete), K times each.
"""
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from std_msgs.msg import String

from law_nav import corpus, score
from law_nav.bag import BagError
from law_nav.planner.settings import BUSY_POLICIES
from law_nav.ros.planner_client import PlannerClient, planner_client
from law_nav.ros.processes import PLANNER, SIM, Child, isolate, sim_params
from law_nav.wire import AUTO_ID, FINISHED
from law_nav_sim.world import WorldError

STARTUP = 180.0      # seconds for a sim or planner to come up on a busy machine
ANSWER = 120.0       # seconds for one outcome
GARBAGE_SHARE = 0.1
SAMPLE_EVERY = 100   # instructions between resource samples


class CountingClient(PlannerClient):
    """A PlannerClient that counts outcomes per id and times each step it sees on the wire."""

    def __init__(self, name, **kwargs):
        """Create the endpoints; nothing counted yet."""
        super().__init__(name, **kwargs)
        self.counts = {}          # outcome id -> how many outcomes had it
        self.arrivals = []        # outcome ids in arrival order
        self.latencies = []       # seconds from an observation to the next action
        self._observed = None     # (arrival time, result) of the latest observation

    def _on_outcome(self, msg):
        super()._on_outcome(msg)
        ident = json.loads(msg.data)['id']
        self.counts[ident] = self.counts.get(ident, 0) + 1
        self.arrivals.append(ident)

    def _on_observation(self, msg):
        super()._on_observation(msg)
        self._observed = (time.monotonic(), self.observation['result'])

    def _on_action(self, msg):
        super()._on_action(msg)
        if self._observed and self._observed[1] not in ('reset', 'stopped'):   # the planner's turn
            self.latencies.append(time.monotonic() - self._observed[0])
        self._observed = None


def resources(pid):
    """{rss_mib, fds, threads} of a live process, from /proc."""
    status = Path(f'/proc/{pid}/status').read_text().splitlines()
    fields = dict(line.split(':', 1) for line in status if ':' in line)
    return {'rss_mib': int(fields['VmRSS'].split()[0]) / 1024, 'threads': int(fields['Threads']),
            'fds': len(os.listdir(f'/proc/{pid}/fd'))}


def garbage(rng, i, max_chars=10_000):
    """(data, id the outcome must carry or None for an automatic one) of one garbage instruction."""
    kind = rng.randrange(9)
    letters = 'abcdefghijklmnopqrstuvwxyz  .,;!?{}[]"\'\\\t\n\r\x07\x08\x1b\x7fäöü向前走🚶'
    if kind == 0:
        return ''.join(rng.choice(letters) for _ in range(rng.randrange(1, 80))).lstrip('{['), None
    if kind == 1:
        text = json.dumps({'id': f'g{i}', 'text': 'go forward'})
        return text[:rng.randrange(1, len(text))], None                    # truncated JSON
    if kind == 2:
        return json.dumps({'id': f'g{i}', 'text': rng.choice([5, None, [1], {'a': 1}])}), f'g{i}'
    if kind == 3:
        return 'go forward ' * (max_chars // 10), None                      # too long
    if kind == 4:
        return rng.choice(['', ' ', '\n\t', '...', '🚶 🛋️']), None           # no words
    if kind == 5:
        return '\x1b[1;31mgo\x1b[0m \x1b]0;title\x07forward\x1b[K', None     # terminal codes
    if kind == 6:
        return json.dumps([1, 'go', None]), None                            # JSON, not an object
    if kind == 7:
        return json.dumps({'id': f'g{i}', 'sentences': 'not a list'}), f'g{i}'
    return ''.join(chr(rng.randrange(0x20, 0x3000)) for _ in range(40)).lstrip('{['), None


def corpus_mix(map_name, rng):
    """Shuffled (id, start pose list, text or sentence list) of ``map_name``: sentences and paragraphs."""
    single = [e for e in corpus.load_single() if e.map == map_name]
    by_id = {e.id: e for e in single}
    paragraphs = [e for e in corpus.load_paragraphs() if e.map == map_name and e.sentence_ids]
    items = [(e.id, list(e.start), e.text) for e in single] + \
        [(e.id, list(e.start), [by_id[i].text for i in e.sentence_ids]) for e in paragraphs]
    rng.shuffle(items)
    return items


def percentile(values, q):
    """The q-th percentile (0-100) of ``values`` (nearest rank); None if empty."""
    if not values:
        return None
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q / 100 * len(ordered)))]


class Graph:
    """The sim and a planner as child processes, and a CountingClient in this process."""

    def __init__(self, client, world, start, model, planner_params=()):
        """Start both children; wait until the client is matched with them."""
        self.client, self.world, self.start = client, world, list(start)
        self.model, self.planner_params = model, list(planner_params)
        self.sim = self.planner = None
        self.start_sim()
        self.start_planner()

    def start_sim(self):
        """Start (or restart) the sim and wait for its observation."""
        self.sim = Child('sim', SIM,
                         sim_params(self.world, self.start))
        seq = (self.client.observation or {}).get('seq')
        self.client.spin_until(lambda: self.sim.check() is None and self.client.observation is not None
                               and self.client.observation.get('seq') != seq
                               and self.client.action_pub.get_subscription_count() > 0,
                               'the sim', STARTUP)

    def start_planner(self, params=()):
        """Start (or restart) the planner and wait until its endpoints are matched and new."""
        c = self.client
        old = {bytes(i.endpoint_gid) for topic in ('/instruction', '/outcome')
               for i in c.get_subscriptions_info_by_topic(topic) + c.get_publishers_info_by_topic(topic)}
        self.planner = Child('planner', PLANNER,
                             [f'model:={self.model}', *self.planner_params, *params])

        def ready():
            self.planner.check()
            subs = c.get_subscriptions_info_by_topic('/instruction')
            pubs = c.get_publishers_info_by_topic('/outcome')
            fresh = any(bytes(i.endpoint_gid) not in old for i in subs) and \
                any(bytes(i.endpoint_gid) not in old for i in pubs)
            return fresh and c.instruction_pub.get_subscription_count() >= len(subs) and \
                c.outcome_sub.get_publisher_count() >= len(pubs)
        c.spin_until(ready, 'the planner (new endpoints matched)', STARTUP)

    def planner_log(self):
        """The planner's output so far."""
        self.planner.log.seek(0)
        return self.planner.log.read()

    def kill(self, name):
        """SIGKILL the sim or the planner and reap it."""
        child = getattr(self, name)
        child.proc.kill()
        child.proc.wait()
        child.log.close()

    def close(self):
        """Stop both children."""
        for child in (self.planner, self.sim):
            if child is not None and child.proc.poll() is None:
                child.stop()


@contextmanager
def graph(world, start, model, planner_params=()):
    """Yield a Graph on its own client context; stop everything afterwards."""
    isolate()
    with planner_client('law_nav_soak', CountingClient) as c:
        g = None
        try:
            g = Graph(c, world, start, model, planner_params)
            yield g
        finally:
            if g is not None:
                g.close()


def one_outcome(c, ident, timeout=ANSWER):
    """Wait for the outcome of ``ident``; return it."""
    return c.outcome(ident, timeout)


def soak(model, map_name, n, seed=0, garbage_share=GARBAGE_SHARE, progress=None):
    """Run ``n`` instructions one at a time; return the figures (see module doc)."""
    rng = random.Random(seed)
    items = corpus_mix(map_name, rng)
    statuses, samples, kinds, auto = {}, [], {'corpus': 0, 'garbage': 0}, 0
    t0 = time.monotonic()
    with graph(map_name, items[0][1], model) as g:
        c = g.client
        for i in range(n):
            if rng.random() < garbage_share:
                data, ident = garbage(rng, i)
                if ident is None:
                    auto += 1
                    ident = f'{AUTO_ID}{auto}'
                c.instruction_pub.publish(String(data=data))
                kinds['garbage'] += 1
            else:
                ex_id, start, text = items[i % len(items)]
                seq = c.reset_to(start, ANSWER)
                ident = c.send(text, f's{i}-{ex_id}', min_seq=seq)
                kinds['corpus'] += 1
            out = one_outcome(c, ident)
            statuses[out['status']] = statuses.get(out['status'], 0) + 1
            if i % SAMPLE_EVERY == 0 or i == n - 1:
                samples.append({'i': i, 'sim': resources(g.sim.proc.pid),
                                'planner': resources(g.planner.proc.pid)})
            if progress:
                progress(i + 1, n)
        _settle(c, 2.0)   # late duplicates would arrive now
        duplicates = {k: v for k, v in c.counts.items() if v != 1}
        window = max(1, min(1000, len(c.latencies) // 10))   # steps: a tenth, at most 1000
        first, last = c.latencies[:window], c.latencies[-window:]
    return {'n': n, 'kinds': kinds, 'statuses': statuses, 'outcomes': len(c.arrivals),
            'distinct': len(c.counts), 'duplicates': duplicates, 'missing': n - len(c.counts),
            'seconds': time.monotonic() - t0, 'samples': samples, 'window': window,
            'latency_ms': {'first': _latency(first), 'last': _latency(last)}, 'steps': len(c.latencies)}


def _latency(values):
    return {'n': len(values), 'median': _ms(statistics.median(values) if values else None),
            'p99': _ms(percentile(values, 99))}


def _ms(seconds):
    return None if seconds is None else round(1000 * seconds, 2)


def _settle(client, seconds):
    """Spin for ``seconds`` (late duplicates would arrive now)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        client.spinner.spin_once(timeout_sec=0.05)


def burst(model, map_name, n, queue_size=10, seed=0):
    """Publish ``n`` instructions as fast as possible under each busy policy; return figures."""
    rng = random.Random(seed)
    items = [it for it in corpus_mix(map_name, rng) if isinstance(it[2], str)]
    results = {}
    with graph(map_name, items[0][1], model) as g:
        c = g.client
        for policy in BUSY_POLICIES:
            g.kill('planner')
            g.start_planner([f'busy_policy:={policy}', f'queue_size:={queue_size}'])
            seq = c.reset_to(items[0][1], ANSWER)
            ids = [f'b-{policy}-{i}' for i in range(n)]
            t0 = time.monotonic()
            for i, ident in enumerate(ids):
                c.send(items[i % len(items)][2], ident, min_seq=seq)
            sent = time.monotonic() - t0
            try:
                c.spin_until(lambda ids=ids: all(i in c.counts for i in ids), f'{n} outcomes', ANSWER * 3)
            except TimeoutError:
                pass
            _settle(c, 2.0)
            outs = [c.outcomes[i] for i in ids if i in c.outcomes]
            by_status = {}
            for o in outs:
                by_status[o['status']] = by_status.get(o['status'], 0) + 1
            reasons = sorted({_reason_kind(o['reason']) for o in outs
                              if o['status'] in ('rejected', 'preempted')})
            after = c.instruct(items[1][2], ANSWER, min_seq=c.reset_to(items[1][1], ANSWER))
            results[policy] = {
                'n': n, 'publish_seconds': round(sent, 3), 'outcomes': len(outs),
                'missing': n - len(outs), 'duplicates': sum(1 for i in ids if c.counts.get(i, 0) > 1),
                'statuses': by_status, 'reasons': reasons,
                'documented': _as_documented(policy, outs, queue_size),
                'serves_after': after['status'] in FINISHED}
    return results


def _reason_kind(reason):
    for kind in ('queue full', 'busy with instruction', 'preempted by instruction'):
        if reason.startswith(kind):
            return kind
    return reason[:40]


def _as_documented(policy, outs, queue_size):
    """Whether the outcomes are what msg_docs/planner.md says the busy policy does."""
    ran = [o for o in outs if o['status'] in FINISHED]
    if policy == 'queue':   # at most one running + queue_size waiting at a time: the rest queue-full
        return all(o['reason'].startswith('queue full') for o in outs if o['status'] == 'rejected') \
            and len(ran) >= 1
    if policy == 'reject':
        return all(o['reason'].startswith('busy with instruction')
                   for o in outs if o['status'] == 'rejected')
    return all(o['reason'].startswith('preempted by instruction')
               for o in outs if o['status'] == 'preempted') \
        and outs[-1]['status'] in FINISHED   # the last one is never preempted


def _rounds(map_name, start, model, params, k, one_round):
    """Run ``one_round(graph, r)`` for r < ``k`` in one graph; summarise the rows it returns."""
    with graph(map_name, start, model, params) as g:
        return _fault_summary([one_round(g, r) for r in range(k)])


def fault_sim(model, map_name, k, seed=0):
    """Kill -9 the sim mid-episode and restart it, ``k`` times; return figures."""
    rng = random.Random(seed)
    items = [it for it in corpus_mix(map_name, rng) if isinstance(it[2], list)]   # long paragraphs

    def kill_the_sim(g, r):
        c = g.client
        ident, start, sentences = f'fs{r}', items[r % len(items)][1], items[r % len(items)][2]
        seq = c.reset_to(start, ANSWER)
        seen = len(c.actions)
        c.send(sentences, ident, min_seq=seq)
        c.spin_until(lambda s=seen: len(c.actions) > s, f'a first action of {ident}', ANSWER)
        g.kill('sim')
        g.start_sim()
        out = one_outcome(c, ident)
        line = f'instruction {ident}: {out["status"]}'
        deadline = time.monotonic() + 10.0   # the log line is written just after the outcome
        while line not in g.planner_log() and time.monotonic() < deadline:
            _settle(c, 0.2)
        told = line in g.planner_log()
        after = c.instruct(sentences[0], ANSWER, min_seq=c.reset_to(start, ANSWER))
        return {'status': out['status'], 'says_restarted': 'restarted' in out['reason'],
                'logged': told, 'recovered': after['status'] in FINISHED, 'once': c.counts.get(ident) == 1}

    return _rounds(map_name, items[0][1], model, ['observation_timeout:=120.0'], k, kill_the_sim)


def fault_planner(model, map_name, k, seed=0, queued=3):
    """Kill -9 the planner mid-queue and restart it, ``k`` times; re-send what it held."""
    rng = random.Random(seed)
    items = corpus_mix(map_name, rng)

    def kill_the_planner(g, r):
        c = g.client
        done = c.instruct(items[r % len(items)][2], ANSWER,
                          min_seq=c.reset_to(items[r % len(items)][1], ANSWER))   # finished before
        start = items[(r + 1) % len(items)][1]
        seq = c.reset_to(start, ANSWER)
        held = [f'fp{r}-{j}' for j in range(1 + queued)]
        seen = len(c.actions)
        long = next(it[2] for it in items if isinstance(it[2], list))
        for ident in held:
            c.send(long, ident, min_seq=seq)
        c.spin_until(lambda s=seen: len(c.actions) > s, f'a first action of {held[0]}', ANSWER)
        g.kill('planner')
        lost = [i for i in held if i not in c.counts]   # the dead planner never answers these
        g.start_planner()
        for ident in lost:   # what a client does when its planner dies: send them again
            c.send(long, ident, min_seq=c.reset_to(start, ANSWER))
            one_outcome(c, ident)
        _settle(c, 1.0)
        return {'status': 'lost then re-sent' if lost else 'answered before the kill',
                'lost': len(lost), 'kept': c.outcomes.get(done['id']) == done,
                'logged': 'ready:' in g.planner_log(),
                'recovered': all(c.outcomes[i]['status'] in FINISHED for i in held),
                'once': all(c.counts.get(i) == 1 for i in held)}

    return _rounds(map_name, items[0][1], model, ['busy_policy:=queue'], k, kill_the_planner)


def fault_record(models, map_name, k, limit, seed=0, tries=4):
    """Kill -9 ``law-nav record`` at a random point, then ``--resume`` until done, ``k`` times."""
    rng = random.Random(seed)
    rows = []
    isolate()
    for _ in range(k):
        with tempfile.TemporaryDirectory(prefix='law_nav_soak_bag_') as d:
            path = Path(d) / 'run'
            cmd = [sys.executable, '-m', 'law_nav.cli', 'record', '--models', str(models), '--task',
                   'single', '--map', map_name, '--limit', str(limit), '--bag', str(path), '--split', '3']
            with open(Path(d) / 'log', 'w') as log:
                proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
                delay = rng.uniform(0.05, 0.6) * _record_seconds(limit)
                try:
                    proc.wait(delay)
                    killed = False
                except subprocess.TimeoutExpired:
                    proc.send_signal(signal.SIGKILL)
                    proc.wait()
                    killed = True
            resumes, status, said = 0, None, ''
            while status != 0 and resumes < tries:
                resumes += 1
                done = subprocess.run(cmd + ['--resume'], capture_output=True, text=True, timeout=900)
                status, said = done.returncode, said + done.stdout + done.stderr
            try:
                report, _, unfinished = score.score(path) if status == 0 else ({'n': 0}, None, None)
            except (BagError, WorldError) as e:
                report, unfinished, said = {'n': 0}, None, said + str(e)
            rows.append({'status': 'killed' if killed else 'finished before the kill',
                         'delay': round(delay, 1),
                         'resumes': resumes, 'recovered': status == 0 and report['n'] == limit,
                         'scored': report['n'], 'unfinished': unfinished,
                         'logged': 'finished episode(s) into' in said,
                         'once': report['n'] == limit and not unfinished})
    return _fault_summary(rows)


def in_parallel(commands, base_domain):
    """Run each command (an argv list) as a child process on a ROS domain of its own, at once.

    Return their exit statuses; their output goes to this process's stderr.
    """
    procs = [subprocess.Popen(cmd, env={**os.environ, 'ROS_DOMAIN_ID': str(base_domain + i)})
             for i, cmd in enumerate(commands)]
    return [p.wait() for p in procs]


def _record_seconds(limit):
    """A guess at how long ``law-nav record --limit`` takes here: start-up plus the examples."""
    return 12.0 + 0.5 * limit


def _fault_summary(rows):
    statuses = {}
    for row in rows:
        statuses[row['status']] = statuses.get(row['status'], 0) + 1
    return {'k': len(rows), 'statuses': statuses, 'recovered': sum(r['recovered'] for r in rows),
            'logged': sum(r['logged'] for r in rows), 'once': sum(r['once'] for r in rows), 'rows': rows}


def markdown(results, command, date):
    """docs/RELIABILITY.md for ``results`` {soak, burst, faults, inputs}."""
    s, lines = results.get('soak'), ['# Reliability: load, faults and hostile input', '',
                                      f'Measured {date} on this project\'s 2-core machine (shared with '
                                      'training runs), regenerated by:', '', f'```\n{command}\n```', '']
    lines += ['| what | tried | held | nothing lost |', '|---|---|---|---|']
    if s:
        first, last = s['samples'][0], s['samples'][-1]
        lines.append(f'| soak: corpus sentences and paragraphs with {s["kinds"]["garbage"]} garbage '
                     f'| {s["n"]} instructions | statuses {_counts(s["statuses"])} | '
                     f'{s["distinct"]} ids, each with exactly one outcome: '
                     f'{not s["duplicates"] and not s["missing"]} |')
    for policy, b in (results.get('burst') or {}).items():
        lines.append(f'| burst, busy_policy {policy} | {b["n"]} published in {b["publish_seconds"]} s | '
                     f'{_counts(b["statuses"])}; as documented: {b["documented"]}; serves after: '
                     f'{b["serves_after"]} | {b["outcomes"]}/{b["n"]} outcomes, '
                     f'{b["duplicates"]} duplicates |')
    for name, f in (results.get('faults') or {}).items():
        lines.append(f'| fault: {FAULTS[name]} | {f["k"]} times | {_counts(f["statuses"])}; recovered '
                     f'{f["recovered"]}/{f["k"]}, said so in outcome or log {f["logged"]}/{f["k"]} | '
                     f'exactly once / complete {f["once"]}/{f["k"]} |')
    if s:
        lines.append(f'| hostile input | {s["kinds"]["garbage"]} garbage instructions in the soak (9 kinds); '
                     'the property-based tests of `test/test_hostile_input.py` (instruction text and JSON, '
                     'observations, action words, world, model and bag files) | a clear error or reason '
                     'each, the nodes go on | one outcome each |')
    if s:
        lines += ['', '## Soak: resources and step latency', '',
                  f'{s["n"]} instructions in {s["seconds"]:.0f} s ({s["kinds"]["corpus"]} corpus, '
                  f'{s["kinds"]["garbage"]} garbage), {s["steps"]} planner steps timed.', '',
                  '| process | | first sample | last sample |', '|---|---|---|---|']
        for proc in ('sim', 'planner'):
            for key, label in (('rss_mib', 'resident memory (MiB)'), ('fds', 'open file descriptors'),
                               ('threads', 'threads')):
                lines.append(f'| {proc} | {label} | {first[proc][key]:.1f} | {last[proc][key]:.1f} |'
                             if key == 'rss_mib' else
                             f'| {proc} | {label} | {first[proc][key]} | {last[proc][key]} |')
        f, la = s['latency_ms']['first'], s['latency_ms']['last']
        lines += ['', f'Step latency (an observation reaching this client to the planner\'s next action '
                      f'reaching it), first vs last {s["window"]} steps:', '',
                  '| | steps | median (ms) | p99 (ms) |', '|---|---|---|---|',
                  f'| first {s["window"]} | {f["n"]} | {f["median"]} | {f["p99"]} |',
                  f'| last {s["window"]} | {la["n"]} | {la["median"]} | {la["p99"]} |']
    lost = {p: b['missing'] for p, b in (results.get('burst') or {}).items() if b['missing']}
    if lost:
        lines += ['', '## Lost in the burst', '', LOST.format(
            lost=', '.join(f'{n} under {p}' for p, n in lost.items()),
            n=next(iter(results['burst'].values()))['n'])]
    lines += ['', '## What each row means', '', NOTES]
    return '\n'.join(lines) + '\n'


LOST = """\
Of {n} instructions published back to back, {lost} got no outcome at all. `/instruction` and
`/outcome` are reliable with a keep-last history of 1000 on both ends (msg_docs/planner.md; it was
100 until a burst of 1000 lost 79-89% of them): more in flight than that overruns it, and DDS drops
the oldest samples before the planner has taken them (or before this client has read their
outcomes).
"""
FAULTS = {'sim': 'kill -9 the sim mid-episode, restart it',
          'planner': 'kill -9 the planner mid-queue, restart it',
          'record': 'kill -9 `law-nav record` at a random point, then `--resume`'}
NOTES = """\
- **Soak**: one instruction at a time; corpus ones start after a `/reset` to their start pose
  (`min_seq`), garbage ones (random text, truncated or ill-typed JSON, too long, no words,
  terminal codes) are published as they are. Every id must get exactly one `/outcome`; the
  client counts them, and listens 2 s more at the end for late duplicates.
- **Burst**: the instructions are published back to back, then every outcome is awaited. Under
  `queue` the ones arriving with the queue full are `rejected` ("queue full"), under `reject` the
  ones arriving while busy ("busy with instruction"), under `preempt` each is preempted by the
  next ("preempted by instruction"), and the last always runs. "serves after": a normal
  instruction afterwards finishes.
- **Sim killed**: the instruction in flight ends `preempted` ("the sim was reset or restarted
  mid-run") as soon as the new sim's first observation arrives, and the planner logs it; the next
  instruction finishes.
- **Planner killed**: instructions it held (running or queued) get no outcome from a dead
  process; the client sees which ids have none and sends them again to the restarted planner,
  where each gets exactly one. Outcomes received before the kill are kept ("nothing finished is
  lost"); "said so" counts the new planner's ready line in its log.
- **Recording killed**: `law-nav record` is killed with SIGKILL after a random delay; the same
  command with `--resume` runs until it exits 0 (its report says how many episodes it recorded,
  how many were finished earlier, and which unfinished storage files it ignores), and
  `law-nav score` must then find every example finished exactly once.
- The three parts run at the same time, each as its own process on its own ROS domain, so the
  figures are measured on a machine loaded by all three (and by whatever else runs: here six
  training processes at nice 0 and other test suites, which is why the run is `nice -n 2`, not
  more). Step latencies include that load, so first vs last compares the machine's load as much
  as the planner; memory, descriptors and threads do not depend on it.
"""


def held(results):
    """Whether every instruction got exactly one outcome and every fault was survived."""
    s = results.get('soak')
    ok = s is None or (not s['duplicates'] and not s['missing'])
    ok &= all(not b['missing'] and not b['duplicates'] and b['documented'] and b['serves_after']
              for b in (results.get('burst') or {}).values())
    ok &= all(f['recovered'] == f['once'] == f['k'] for f in (results.get('faults') or {}).values())
    return ok


def _counts(d):
    return ', '.join(f'{k} {v}' for k, v in sorted(d.items())) or '—'

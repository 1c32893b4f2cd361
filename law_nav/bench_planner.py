"""``law-nav bench-planner``: the planner's step latency and closed-loop throughput, in one run.

The sim runs as a subprocess; the planner node runs in this process, in its own rclpy context and
executor thread, so that its steps can be timed: an observation reaching ``Planner.observe`` (the
JSON already parsed), the model's step (``Policy.step``: features and the ensemble's forward
pass), and the decided action's ``publish`` returning. A step's latency runs from the observation
that answers one action to the publishing of the next; each instruction's first action (decided
on an observation that arrived before the instruction) is not counted. The same sentences are then
decoded offline by ``greedy.follow``, with the same policy, for instructions per second and a check
that the actions agree (this part runs the planner with ``decode:=greedy``).

Then each decoding configuration of ``FIRST_ACTION`` (greedy; beam; beam with the speaker and
reorientation, the planner's defaults) follows the same sentences, and the time from each
instruction's arrival to its first action is reported (median, p99), also in reference steps: the
p99 divided by the CPU reference step of the same run (``law_nav.timing``).
"""
import math
import os
import random
import re
import statistics
import subprocess
import sys
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import LoggingSeverity
from rclpy.parameter import Parameter

from law_nav import corpus, greedy, progress
from law_nav.checkpoint import folder_lang, load_policy
from law_nav.ros.planner_client import planner_client
from law_nav.ros.processes import PLANNER, SIM, STARTUP, Child, isolate, sim_params
from law_nav.timing import percentiles, reference_step


def examples(world, n, seed, lang='en'):
    """``n`` single sentences of map ``world`` in language ``lang`` (seeded sample)."""
    pool = [e for e in corpus.load_single(lang=lang) if e.map == world]
    return random.Random(seed).sample(pool, min(n, len(pool)))


FIRST_ACTION = {   # decoding configurations timed from instruction to first action: planner parameters
    'greedy': {'decode': 'greedy'},
    'beam': {'decode': 'beam', 'speaker': 'none', 'reorient': 'off'},
    'beam + speaker + reorientation': {'decode': 'beam', 'reorient': 'first'},   # the defaults
}


def closed_loop(sample):
    """Follow every example over DDS (sim reset to its start first); return outcomes and times."""
    outcomes, loop_seconds, reset_seconds = [], 0.0, 0.0
    with planner_client('law_nav_bench') as c:
        c.wait_ready(STARTUP)   # the sim child may still be importing
        c.wait_planner(STARTUP)
        c.instruct(sample[0].text, min_seq=c.reset_to(sample[0].start))   # warm-up, not timed
        for e in progress.bar(sample, 'closed loop', unit='instruction'):   # outside the timed steps
            t0 = time.perf_counter()
            seq = c.reset_to(e.start)
            t1 = time.perf_counter()
            outcomes.append(c.instruct(e.text, min_seq=seq))
            loop_seconds += time.perf_counter() - t1
            reset_seconds += t1 - t0
    return outcomes, loop_seconds, reset_seconds


def resident_mb(pid):
    """Resident memory of process ``pid`` in MB (VmRSS)."""
    for line in open(f'/proc/{pid}/status'):
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def import_seconds(module, names):
    """``python -X importtime -c 'import module'``: cumulative seconds of ``module`` and of ``names``."""
    done = subprocess.run([sys.executable, '-X', 'importtime', '-c', f'import {module}'],
                          capture_output=True, text=True, check=True)
    cumulative = {}
    for line in done.stderr.splitlines():
        parts = line.split('|')
        if len(parts) == 3 and parts[1].strip().isdigit():
            cumulative.setdefault(parts[2].strip(), int(parts[1]) / 1e6)
    return {name: cumulative.get(name, 0.0) for name in (module, *names)}


def ready_logged(child):
    """The wall-clock time of the child's ``ready`` log line (its node built), or None."""
    for line in child.output().splitlines():
        if (found := READY.search(line)) is not None:
            return float(found.group(1))
    return None


READY = re.compile(r'\[(\d+\.\d+)\] \[\w+\]: ready')   # [INFO] [1765900000.123] [sim]: ready: ...


def processes(model, world, sample, instructions, timeout=STARTUP):
    """The sim and the planner as processes of their own: start-up, and memory after instructions.

    Start-up runs from starting a process to what a client can use: the sim's first observation
    with /action matched; the planner's /instruction, /outcome and /action matched (model loaded
    and warmed up), then its first outcome. ``*_node_ready_s`` is when the node logged ``ready``
    (imports, model and endpoints done); the rest, to the client's match, is DDS discovery.
    """
    out = {}
    t0, wall = time.perf_counter(), time.time()
    sim = Child('sim', SIM, sim_params(world, sample[0].start))
    planner = None
    try:
        with planner_client('law_nav_bench_processes') as c:
            c.wait_ready(timeout)
            out['sim_ready_s'] = time.perf_counter() - t0
            out['sim_node_ready_s'] = (ready_logged(sim) or float('nan')) - wall
            t0, wall = time.perf_counter(), time.time()
            planner = Child('planner', PLANNER, [f'model:={model}'])
            c.wait_planner(timeout)
            out['planner_ready_s'] = time.perf_counter() - t0
            first = [c.instruct(sample[0].text, min_seq=c.reset_to(sample[0].start))]
            out['planner_first_outcome_s'] = time.perf_counter() - t0
            out['planner_node_ready_s'] = (ready_logged(planner) or float('nan')) - wall
            out['load_average_at_start_up'] = os.getloadavg()[0]
            t1 = time.perf_counter()
            out['rss_mb_after'] = {}      # instructions: [planner, sim], at 1, 10, 100, ...
            for i in range(1, instructions + 1):
                if i == instructions or math.log10(i).is_integer():
                    out['rss_mb_after'][i] = [resident_mb(planner.proc.pid), resident_mb(sim.proc.pid)]
                if i < instructions:
                    e = sample[i % len(sample)]
                    first.append(c.instruct(e.text, min_seq=c.reset_to(e.start)))
            out['instructions'] = len(first)
            out['instructions_per_s_with_resets'] = (len(first) - 1) / (time.perf_counter() - t1)
            out['planner_rss_mb'] = resident_mb(planner.proc.pid)
            out['sim_rss_mb'] = resident_mb(sim.proc.pid)
            out['outcomes'] = {s: sum(o['status'] == s for o in first) for s in {o['status'] for o in first}}
    finally:
        for child in (planner, sim):
            if child is not None:
                child.stop()
    return out


def start_up_costs(model):
    """Where start-up time goes: imports (``-X importtime``), loading the model, its warm-up."""
    t0 = time.perf_counter()
    policy = load_policy(model)
    loaded = time.perf_counter()
    greedy.warm(policy)
    return {'planner_imports_s': import_seconds(PLANNER, ('torch', 'rclpy', 'rclpy.node')),
            'sim_imports_s': import_seconds(SIM, ('rclpy', 'numpy', 'geometry_msgs.msg')),
            'model_load_s': loaded - t0, 'warm_up_s': time.perf_counter() - loaded}


class InProcessPlanner:
    """The planner node in this process (own context, executor thread), with parameter overrides."""

    def __init__(self, planner_node, params):
        """Start ``planner_node`` with ``params`` ({name: value}), spinning on a thread of its own."""
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = planner_node(context=self.context,
                                 parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        self.node.get_logger().set_level(LoggingSeverity.WARN)   # no line per instruction
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        threading.Thread(target=self.executor.spin, daemon=True).start()

    def close(self):
        """Stop spinning and destroy the node."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def first_actions(planner_node, model, speaker, sample):
    """{configuration: times from instruction to first action (s)} of each of ``FIRST_ACTION``."""
    out = {}
    for name, params in FIRST_ACTION.items():
        params = {**params, **({'speaker': speaker} if speaker and 'speaker' not in params else {})}
        planner = InProcessPlanner(planner_node, {'model': str(model), **params})
        try:
            times = planner.node.steps.first_actions = []
            closed_loop(sample)
            out[name] = {'times': times[1:], 'speaker': planner.node.planner.reranker is not None}
        finally:
            planner.close()
    return out


def bench(planner_node, model, world, n, seed, instructions=0, startup=STARTUP, speaker=''):
    """Run the benchmark; return the report dict.

    ``planner_node`` is the node class run in this process (``law_nav.ros.planner_node.PlannerNode``):
    the verb passes it in, so that this module stays below the node in the import graph.
    ``speaker``: the planner's ``speaker`` parameter for the configurations that rerank.
    """
    sample = examples(world, n, seed, folder_lang(model))   # sentences in the model's language
    isolate()
    load = [os.getloadavg()[0]]
    reference = [reference_step()]
    sim = Child('sim', SIM, sim_params(world, sample[0].start))
    try:
        planner = InProcessPlanner(planner_node, {'model': str(model), 'decode': 'greedy'})
        try:
            node = planner.node
            latencies = node.steps.history = []          # the node's own step timer
            model_steps = node.planner.policy.step_seconds = []
            outcomes, loop_seconds, reset_seconds = closed_loop(sample)
        finally:
            planner.close()
        reference.append(reference_step())
        timed = first_actions(planner_node, model, speaker, sample)
    finally:
        sim.stop()
    policy, w = node.planner.policy, corpus.world(world)
    policy.step_seconds = None   # untimed again
    t0 = time.perf_counter()
    offline = [greedy.follow(policy, w, e.start, [e.tokens])[0] for e in sample]
    offline_seconds = time.perf_counter() - t0
    same = sum(o['actions'] == a for o, a in zip(outcomes, offline))
    reference.append(reference_step())
    load.append(os.getloadavg()[0])
    ref = statistics.mean(reference)
    lat, step = percentiles(latencies), percentiles(model_steps)
    report = {'model': str(model), 'members': policy.model.members, 'world': world, 'lang': policy.lang,
              'instructions': len(sample), 'actions': sum(len(o['actions']) for o in outcomes),
              'step_latency': lat, 'model_step': step,
              'closed_loop_per_s': len(sample) / loop_seconds,
              'closed_loop_with_resets_per_s': len(sample) / (loop_seconds + reset_seconds),
              'offline_greedy_per_s': len(sample) / offline_seconds,
              'same_actions_as_offline': f'{same}/{len(sample)}',
              'reference_step_ms': 1e3 * ref, 'reference_step_ms_before_after': [1e3 * r for r in reference],
              'load_average_before_after': load,
              'ratios': {'model_step_median_over_reference': step['median_ms'] / (1e3 * ref),
                         'latency_median_over_reference': lat['median_ms'] / (1e3 * ref),
                         'latency_p99_over_reference': lat['p99_ms'] / (1e3 * ref),
                         'closed_loop_over_offline_step_by_step': offline_seconds / loop_seconds},
              'first_action': {name: {**percentiles(t['times']), 'speaker': t['speaker'],
                                      'p99_reference_steps': percentiles(t['times'])['p99_ms'] / (1e3 * ref),
                                      'median_reference_steps':
                                          percentiles(t['times'])['median_ms'] / (1e3 * ref)}
                               for name, t in timed.items()}}
    if instructions:
        report['processes'] = processes(model, world, sample, instructions, startup)
        report['start_up_costs'] = start_up_costs(model)
    return report

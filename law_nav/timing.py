"""The CPU reference every speed figure is compared with, measured in the same run.

Machines here are shared and busy: a figure alone says little, its ratio to this reference
(a bare ``torch.nn.LSTMCell(178, 100)`` step at batch 1, one thread) measured next to it says more.
"""
import os
import statistics
import time

import torch

REFERENCE_STEPS = 10_000


def reference_step(steps=REFERENCE_STEPS):
    """Seconds per step of a bare ``torch.nn.LSTMCell(178, 100)`` at batch 1 (the CPU reference)."""
    cell, x = torch.nn.LSTMCell(178, 100), torch.randn(1, 178)
    state = (torch.zeros(1, 100), torch.zeros(1, 100))
    with torch.inference_mode():
        cell(x, state)
        t0 = time.perf_counter()
        for _ in range(steps):
            cell(x, state)
    return (time.perf_counter() - t0) / steps


def against_reference(run, *args, steps=2_000):
    """Run ``run(*args)`` between two reference measurements of ``steps`` steps.

    Return (run's result, its seconds, {'reference_step_ms': mean of the two,
    'reference_step_ms_before_after': both, 'load_average': the 1-minute load average before and
    after}): a figure and the reference it is divided by, measured next to each other.
    """
    before, load = reference_step(steps), os.getloadavg()[0]
    t0 = time.perf_counter()
    result = run(*args)
    seconds = time.perf_counter() - t0
    after = reference_step(steps)
    return result, seconds, {'reference_step_ms': 1e3 * (before + after) / 2,
                             'reference_step_ms_before_after': [1e3 * before, 1e3 * after],
                             'load_average': [load, os.getloadavg()[0]]}


def percentiles(seconds):
    """{'median_ms', 'p99_ms', 'n'} of a list of durations."""
    ordered = sorted(seconds)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))] if ordered else float('nan')
    median = statistics.median(ordered) if ordered else float('nan')
    return {'n': len(ordered), 'median_ms': 1e3 * median, 'p99_ms': 1e3 * p99}

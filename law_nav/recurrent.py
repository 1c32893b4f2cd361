"""Training's steps on a CPU: tensors every step multiplies, the LSTM update, rows that stop early.

A tensor that every step multiplies (an LSTM's recurrent weight W: h_t W; the values the aligner
reads: alpha_t V) gets, left to autograd, a gradient of its full size written and added to the
sum at each step's backward, T times per sequence: on a CPU, with the ensemble's weights many
times larger than a batch of 2 sentences' states, that traffic is most of a training step.
``Reused`` keeps each step's input h_t and output gradient g_t instead and forms dW = sum_t h_t^T
g_t = H^T G once, as one product, after every step's backward has run (the same sum in another
order). Steps still get their input gradient g_t W^T.

A step may run fewer rows than the tensor has: the first k (``Shrinking`` sorts the rows by
length, so the rows still running are always a prefix); the others' states no longer matter.
"""
from typing import NamedTuple

import torch
import torch.nn.functional as F


class Reused:
    """``weight`` (R, n_in, n_out) multiplied by every step's h (k <= R, B, n_in): ``reused(h)``."""

    def __init__(self, weight):
        """Start the tape of one forward pass: the steps' inputs and gradients.

        The tape holds no reference back to the graph (this object holds the taped weight, whose
        graph holds the tape): a cycle through autograd's nodes would never be freed.
        """
        self.tape = Tape([], [])
        self.weight = _Taped.apply(weight, self.tape)

    def __call__(self, h):
        """One step: the product h W."""
        return _Product.apply(h, self.weight, self.tape)


class Tape(NamedTuple):
    """What the steps of one ``Reused`` leave for its gradient: inputs h_t and output gradients g_t."""

    inputs: list
    grads: list


class _Product(torch.autograd.Function):
    """h W whose backward returns the input gradient g W^T and keeps g for the weight's."""

    @staticmethod
    def forward(ctx, h, weight, tape):
        ctx.save_for_backward(weight)
        ctx.tape = tape
        tape.inputs.append(h.detach())
        return torch.bmm(h, weight[:len(h)])

    @staticmethod
    def backward(ctx, grad):
        (weight,) = ctx.saved_tensors
        ctx.tape.grads.append(grad)
        return torch.bmm(grad, weight[:len(grad)].transpose(1, 2)), None, None


class _Taped(torch.autograd.Function):
    """The weight as every step uses it; its backward runs after theirs and forms dW = H^T G."""

    @staticmethod
    def forward(ctx, weight, tape):
        ctx.tape, ctx.rows = tape, len(weight)
        ctx.set_materialize_grads(False)       # the steps hand it no gradient of their own
        return weight.view_as(weight)

    @staticmethod
    def backward(ctx, _):
        tape, rows = ctx.tape, ctx.rows
        h, g = (torch.cat([F.pad(x, (0, 0, 0, 0, 0, rows - len(x))) for x in xs], 1)   # rows past a
                for xs in (tape.inputs, tape.grads[::-1]))   # step's k: zero; backward ran last step first
        tape.inputs.clear()
        tape.grads.clear()
        return torch.bmm(h.transpose(1, 2), g), None


def lstm_update(pre, c):
    """``LSTMCell.gates`` (eq. 5-6 / 10b-c), its backward written out: (h, c) of T [input; h_prev], c_prev.

    The same forward values; the backward forms the gates' gradient as one tensor in a few
    elementwise products, where autograd would take about twenty small ops per step.
    """
    return _LSTMUpdate.apply(pre, c)


class _LSTMUpdate(torch.autograd.Function):
    @staticmethod
    def forward(ctx, pre, c_prev):
        i, f, o, g = pre.chunk(4, -1)
        i, f, o, g = torch.sigmoid(i), torch.sigmoid(f), torch.sigmoid(o), torch.tanh(g)
        c = f * c_prev + i * g                                               # eq. 5 / 10b
        tc = torch.tanh(c)
        ctx.save_for_backward(i, f, o, g, c_prev, tc)
        return o * tc, c                                                     # eq. 6 / 10c

    @staticmethod
    def backward(ctx, dh, dc):
        i, f, o, g, c_prev, tc = ctx.saved_tensors
        if dh is None:
            dh = torch.zeros_like(tc)
        dc = dh * o * (1 - tc * tc) + (0 if dc is None else dc)
        dpre = torch.cat([dc * g * i * (1 - i), dc * c_prev * f * (1 - f), dh * tc * o * (1 - o),
                          dc * i * (1 - g * g)], -1)
        return dpre, dc * f


class Shrinking:
    """Rows (of members, or of members' encoder directions) sorted by decreasing number of steps.

    A row whose sentences have all ended need not run: with the rows in this order the ones still
    running at step t are the first ``active[t]``, so a step is a product with a prefix of the
    weights (``Reused``) and every per-step tensor a prefix of the sorted ones.
    """

    def __init__(self, steps, total):
        """``steps`` (R,): each row's number of steps (the longest of its sentences), of ``total``."""
        self.order = torch.argsort(steps, descending=True, stable=True)
        self.inverse = torch.argsort(self.order)
        ends = steps[self.order].tolist()
        self.active = [sum(e > t for e in ends) for t in range(total)]

    def sort(self, x):
        """``x`` (R, ...) with its rows in this order."""
        return x.index_select(0, self.order)

    def stacked(self, outputs, dim):
        """Step outputs (active[t], ...) as one (R, ...) tensor in the rows' own order, steps at ``dim``.

        The rows that had stopped are zero at those steps.
        """
        rows = len(self.order)
        full = [F.pad(x, (0, 0) * (x.dim() - 1) + (0, rows - len(x))) for x in outputs]
        return torch.stack(full).movedim(0, dim).index_select(0, self.inverse)


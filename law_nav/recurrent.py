"""A recurrence's weight, its gradient summed in one product: dW = sum_t h_t^T g_t = H^T G.

An LSTM multiplies its state by the same weight at every step. Left to autograd, each step's
backward writes a weight-sized gradient and adds it to the sum, T times per sequence: on a CPU,
with the ensemble's weights many times larger than a batch of 2 sentences' states, that traffic
is most of a training step. ``Recurrent`` keeps each step's input h_t and output gradient g_t
instead and forms dW once, as one product of the stacked inputs and gradients, once every step's
backward has run (the same sum in another order). Steps still get their input gradient g_t W^T.
"""
import torch


class Recurrent:
    """``weight`` (M, n_in, n_out) applied to states h (M, B, n_in) at every step: ``recurrent(h)``."""

    def __init__(self, weight):
        """Start the tape of one forward pass."""
        self.inputs, self.grads = [], []
        self.weight = _Taped.apply(weight, self)

    def __call__(self, h):
        """One step: the product h W."""
        return _Product.apply(h, self.weight, self)


class _Product(torch.autograd.Function):
    """h W whose backward returns the input gradient g W^T and keeps g for the weight's."""

    @staticmethod
    def forward(ctx, h, weight, tape):
        ctx.save_for_backward(weight)
        ctx.tape = tape
        tape.inputs.append(h.detach())
        return torch.bmm(h, weight)

    @staticmethod
    def backward(ctx, grad):
        (weight,) = ctx.saved_tensors
        ctx.tape.grads.append(grad)
        return torch.bmm(grad, weight.transpose(1, 2)), None, None


class _Taped(torch.autograd.Function):
    """The weight as every step uses it; its backward runs after theirs and forms dW = H^T G."""

    @staticmethod
    def forward(ctx, weight, tape):
        ctx.tape = tape
        ctx.set_materialize_grads(False)       # the steps hand it no gradient of their own
        return weight.view_as(weight)

    @staticmethod
    def backward(ctx, _):
        tape = ctx.tape
        h, g = torch.cat(tape.inputs, 1), torch.cat(tape.grads[::-1], 1)   # backward ran last step first
        return torch.bmm(h.transpose(1, 2), g), None

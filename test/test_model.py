"""Model shapes and masking, the ensemble rule, and the batched ensemble against per-member runs."""
import torch

from law_nav.features import BLOCKED, INDEX, ITEM_ORDER, NAME_COLUMNS, NUM_FEATURES, SEEN_ORDER
from law_nav.model import LAW, Config, Noise
from law_nav.policy import Policy, Vocabulary
from law_nav.train import feature_mask
from law_nav_sim.observation import observe
from law_nav_sim.world import Pose, load_world

WORDS = ['go', 'forward', 'turn', 'left', 'right', 'to', 'the', 'chair', 'once', 'twice']


def small(members=1, seed=0, **kw):
    torch.manual_seed(seed)
    return LAW(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=6, **kw), members).eval()


def test_forward_shapes():
    model = small(members=3)
    tokens = torch.randint(2, 12, (3, 4, 5))
    lengths = torch.tensor([[5, 3, 1, 4]] * 3)
    y = torch.rand(3, 4, 7, 78)
    logits = model(tokens, lengths, y)
    assert logits.shape == (3, 4, 7, 4)
    assert torch.allclose(logits, stepped(model, tokens, lengths, y), atol=1e-6)


def stepped(model, tokens, lengths, y, noise=None):
    """Teacher forcing by hand: one decoder step per world state, each from the previous state."""
    with torch.no_grad():
        return model.stepped(tokens, lengths, y, noise)


def test_training_forward_is_the_decoders_steps_with_the_same_dropout_masks():
    """LAW.forward (training: everything off the recurrence at once, the backward LSTM over each
    sentence reversed) gives the logits and gradients of ``encode`` and ``step``, dropout masks
    included."""
    g = torch.Generator().manual_seed(3)
    tokens, lengths = torch.randint(2, 12, (3, 4, 6), generator=g), torch.tensor([[6, 2, 1, 5]] * 3)
    y = torch.rand(3, 4, 5, 78, generator=g)
    noise = Noise((torch.rand(3, 4, 6, 8, generator=g) < 0.5) * 2.0,
                  (torch.rand(3, 5, 2, 4, 6, generator=g) < 0.5) * 2.0)
    for kw in ({}, {'init': 'encoder'}, {'head': 'view'}, {'encoder': 'uni'}, {'aligner': 'none'}):
        model = small(members=3, seed=2, **kw)
        forward = model(tokens, lengths, y, noise)
        assert torch.allclose(forward, stepped(model, tokens, lengths, y, noise), atol=1e-6), kw
        assert not torch.allclose(forward, stepped(model, tokens, lengths, y), atol=1e-3), kw
        # and the same gradients (the recurrent weights' summed in one product at the end)
        weights = [p for p in model.parameters()]
        grads = torch.autograd.grad(forward.square().sum(), weights)
        reference = torch.autograd.grad(model.stepped(tokens, lengths, y, noise).square().sum(), weights)
        for (name, _), a, b in zip(model.named_parameters(), grads, reference):
            assert torch.allclose(a, b, atol=1e-5), (kw, name)
        assert any(a.abs().max() > 1e-3 for a in grads)


def test_members_whose_sentences_have_ended_stop_stepping_and_nothing_that_counts_changes():
    """``forward`` with ``steps``: members sorted by their longest path (and encoder rows by their
    longest sentence) step only while one of their sentences runs; within each sentence's words and
    steps the logits, and the gradients of a loss over them, are the decoder's own."""
    g = torch.Generator().manual_seed(4)
    tokens = torch.randint(2, 12, (4, 2, 7), generator=g)
    lengths = torch.tensor([[2, 1], [7, 3], [4, 4], [1, 5]])             # encoder rows end at 2, 7, 4, 5
    steps = torch.tensor([[1, 2], [6, 1], [3, 0], [4, 6]])               # members end at 2, 6, 3, 6
    y = torch.rand(4, 2, 6, 78, generator=g)
    noise = Noise((torch.rand(4, 2, 7, 8, generator=g) < 0.5) * 2.0,
                  (torch.rand(4, 6, 2, 2, 6, generator=g) < 0.5) * 2.0)
    real = (torch.arange(6) < steps[..., None])[..., None]
    for kw in ({}, {'init': 'encoder'}, {'encoder': 'uni'}, {'aligner': 'none'}, {'encoder': 'none'}):
        model = small(members=4, seed=6, **kw)
        shrinking = model(tokens, lengths, y, noise, steps)
        reference = model.stepped(tokens, lengths, y, noise)
        assert torch.allclose(shrinking * real, reference * real, atol=1e-6), kw
        weights = list(model.parameters())
        grads = torch.autograd.grad((shrinking * real).square().sum(), weights)
        expected = torch.autograd.grad((reference * real).square().sum(), weights)
        for (name, _), a, b in zip(model.named_parameters(), grads, expected):
            assert torch.allclose(a, b, atol=1e-5), (kw, name)


def test_padding_changes_nothing():
    for init in ('zero', 'encoder'):
        check_padding(small(members=2, init=init))


def check_padding(model):
    short = torch.randint(2, 12, (2, 1, 3))
    padded = torch.cat([short, torch.zeros(2, 1, 4, dtype=torch.long)], -1)
    y = torch.rand(2, 1, 5, 78)
    a = model(short, torch.full((2, 1), 3), y)
    b = model(padded, torch.full((2, 1), 3), y)
    assert torch.allclose(a, b, atol=1e-6)
    memory = model.encode(padded, torch.full((2, 1), 3))
    _, alpha = model.attend(memory, torch.rand(2, 1, 6))
    assert torch.all(alpha[..., 3:] == 0) and torch.allclose(alpha.sum(-1), torch.ones(2, 1))


def test_ablation_switches_run():
    outputs, g = {}, torch.Generator().manual_seed(5)   # the same input for all nine settings
    tokens, lengths = torch.randint(2, 12, (2, 3, 4), generator=g), torch.full((2, 3), 4)
    y = torch.rand(2, 3, 2, 78, generator=g)
    for aligner in ('multi', 'high', 'none'):
        for encoder in ('bi', 'uni', 'none'):
            model = small(members=2, aligner=aligner, encoder=encoder)
            out = model(tokens, lengths, y)
            assert out.shape == (2, 3, 2, 4)
            assert torch.isfinite(out).all() and torch.allclose(out, stepped(model, tokens, lengths, y),
                                                                 atol=1e-6)
            outputs[aligner, encoder] = out
    # every switch changes the computation, except that without an encoder the multi-level aligner
    # has no h_j to add and is the high-level one
    same = {(a, b) for a in outputs for b in outputs if a < b and torch.allclose(outputs[a], outputs[b])}
    assert same == {(('high', 'none'), ('multi', 'none'))}


def policy_probs(model, tokens, poses):
    world = load_world('demo')
    policy = Policy(model, Vocabulary(WORDS))
    sentence = policy.encode(tokens)
    state = policy.start(sentence, len(poses))
    out = []
    for _ in range(3):
        probs, state = policy.step(sentence, state, [observe(world, p) for p in poses])
        out.append(probs)
    return torch.stack(out)


def demo_poses():
    world = load_world('demo')
    (x, y) = sorted(world.items)[0]
    return [Pose(x, y, h) for h in (0, 90, 180)]


def test_ensemble_is_average_of_members():
    model = small(members=4)
    tokens = ['turn', 'left', 'to', 'the', 'chair']
    together = policy_probs(model, tokens, demo_poses())
    config = model.config
    alone = [policy_probs(LAW.stack(config, [model.member_state(m)]), tokens, demo_poses())
             for m in range(4)]
    assert torch.allclose(together, torch.stack(alone).mean(0), atol=1e-6)


def test_ensemble_of_one_is_the_model():
    model = small(members=1)
    tokens = ['go', 'forward', 'twice']
    probs = policy_probs(model, tokens, demo_poses()[:1])
    world = load_world('demo')
    from law_nav.features import featurize_tensor
    ids = torch.tensor([Vocabulary(WORDS).ids(tokens)])
    memory = model.encode(ids[None], torch.tensor([[3]]))
    state = model.initial_state(memory)
    y = featurize_tensor([observe(world, demo_poses()[0])])[None]
    with torch.no_grad():
        q, _ = model.step(memory, state, y)
    assert torch.allclose(probs[0], torch.softmax(q, -1)[0], atol=1e-6)


def test_loss_per_step_and_per_sentence():
    from law_nav.train import loss_per_member

    class Table:
        features = torch.rand(3, 78)

    model = small(members=2)
    tokens, lengths = torch.randint(2, 12, (2, 2, 4)), torch.full((2, 2), 4)
    rows = torch.randint(0, 3, (2, 2, 3))
    targets = torch.tensor([[[0, 1, 3], [3, -1, -1]]] * 2)      # a 3-step and a 1-step sentence
    logits = model(tokens, lengths, Table.features[rows])
    nll = -torch.log_softmax(logits, -1).gather(-1, targets.clamp(min=0)[..., None])[..., 0]
    per_step = loss_per_member(model, Table, tokens, lengths, rows, targets)
    per_sentence = loss_per_member(model, Table, tokens, lengths, rows, targets, per='sentence')
    assert torch.allclose(per_step, (nll[:, 0].sum(-1) + nll[:, 1, 0]) / 4)
    assert torch.allclose(per_sentence, (nll[:, 0].mean(-1) + nll[:, 1, 0]) / 2)


def test_view_head_scores_each_turn_from_the_view_in_that_direction():
    """head='view': with the deep output and E y_t silenced, swapping the left and right views swaps the
    left and right scores, and the forward and stop scores stay; a new view moves a score."""
    model = small(members=2, head='view')
    with torch.no_grad():
        model.L0.weight.zero_()
        model.E.weight.zero_()                                      # the state no longer sees y_t
        model.L0.bias.copy_(torch.tensor([0.5, -0.25, -0.25, 1.0]))
    tokens, lengths = torch.randint(2, 12, (2, 1, 4)), torch.full((2, 1), 4)
    y = torch.rand(2, 1, 1, 78)
    views = y[..., 6:].unflatten(-1, (4, 18))
    swapped = torch.cat([y[..., :6], views[..., [0, 2, 1, 3], :].flatten(-2)], -1)
    a, b = model(tokens, lengths, y)[:, 0, 0], model(tokens, lengths, swapped)[:, 0, 0]
    assert torch.allclose(a[:, [0, 3]], b[:, [0, 3]], atol=1e-6)
    assert torch.allclose(a[:, [1, 2]], b[:, [2, 1]], atol=1e-6)
    assert torch.allclose(a[:, 3], torch.ones(2))                  # stop: the bias alone
    assert not torch.allclose(a[:, 1], a[:, 2])                     # the two views differ
    plain = small(members=2)
    assert not hasattr(plain, 'A') and len(list(plain.parameters())) < len(list(model.parameters()))


def test_unknown_head_is_refused():
    try:
        Config(vocab_size=5, head='lookaround')
    except ValueError as e:
        assert 'lookaround' in str(e)
    else:
        raise AssertionError('an unknown head was accepted')


def test_projected_memory_steps_like_the_attention_it_replaces():
    """LAW.project (inference): weighting [T_z z_j; L_z z_j] gives the step of z_t = sum alpha z_j.

    Same attention weights and new state, logits equal to float rounding, for every ablation
    switch and with the (M, B, 1, ...) slot view beam search uses.
    """
    configs = [{}, {'init': 'encoder'}, {'aligner': 'high'}, {'aligner': 'none'}, {'encoder': 'uni'},
               {'encoder': 'none'}, {'head': 'view'}]
    tokens = torch.randint(2, 12, (3, 4, 5))
    lengths = torch.tensor([[5, 3, 1, 4]] * 3)
    y = torch.rand(3, 4, 6, 78)
    for kw in configs:
        model = small(members=3, seed=1, **kw)
        with torch.inference_mode():
            plain = model.encode(tokens, lengths)
            projected = model.project(plain)
            assert projected.projected.shape == (3, 4, 5, 5 * model.config.hidden)
            a = b = model.initial_state(plain)
            for t in range(y.shape[2]):
                qa, a, alpha_a = model.step_attending(plain, a, y[:, :, t])
                qb, b, alpha_b = model.step_attending(projected, b, y[:, :, t])
                assert torch.allclose(qa, qb, atol=1e-5), kw
                assert torch.allclose(alpha_a, alpha_b, atol=1e-6), kw
                assert all(torch.allclose(x, z, atol=1e-5) for x, z in zip(a, b)), kw
            slots = model.initial_state(plain)
            slots = tuple(x[:, :, None].expand(-1, -1, 2, -1) for x in slots)   # 2 hypotheses each
            qa, _ = model.step(plain.slots(), slots, y[:, :, :2])
            qb, _ = model.step(projected.slots(), slots, y[:, :, :2])
            assert qb.shape == (3, 4, 2, 4) and torch.allclose(qa, qb, atol=1e-5), kw
            assert not torch.equal(qa[:, :, 0], qa[:, :, 1])   # the two hypotheses differ


def test_a_training_step_leaves_nothing_behind():
    """What the training forward tapes for its one-product gradients is freed with the step: the
    tensors alive after ten forward-backward passes are those alive after two (a reference cycle
    through autograd's graph once kept every step's tape, 4 MB a step on a fold of 10 members)."""
    import gc
    g = torch.Generator().manual_seed(8)
    model = small(members=3, seed=1).train()
    tokens, lengths = torch.randint(2, 12, (3, 2, 5), generator=g), torch.tensor([[5, 2], [3, 3], [1, 4]])
    y, steps = torch.rand(3, 2, 4, 78, generator=g), torch.tensor([[4, 1], [2, 2], [3, 0]])

    def alive():
        gc.collect()
        return sum(type(o) in (torch.Tensor, torch.nn.Parameter) for o in gc.get_objects())
    for n in range(10):
        model(tokens, lengths, y, None, steps).square().sum().backward()
        if n == 1:
            after_two = alive()
    assert alive() == after_two


def test_a_feature_mask_drops_whole_names_and_keeps_the_blocked_flags():
    generators = [torch.Generator().manual_seed(m) for m in range(3)]
    kept = feature_mask(generators, 50, 0.3)
    assert kept.shape == (3, 50, NUM_FEATURES)
    for name, index in INDEX.items():       # a name's columns: all kept or all dropped, per sentence
        columns = (NAME_COLUMNS == index).nonzero().flatten()
        assert len(columns) == 4 + (name in ITEM_ORDER)
        assert (kept[..., columns] == kept[..., columns[:1]]).all(), name
    assert (kept[..., NAME_COLUMNS == len(SEEN_ORDER)] == 1).all()
    assert (kept[..., BLOCKED] == 1).all()
    dropped = 1 - kept[..., NAME_COLUMNS < len(SEEN_ORDER)].mean().item()
    assert 0.2 < dropped < 0.4
    assert not torch.equal(kept[0], kept[1])                  # each member its own draw
    assert (feature_mask(generators, 5, 0.0) == 1).all()
    assert (feature_mask(generators, 5, 1.0) == (NAME_COLUMNS == len(SEEN_ORDER)).float()).all()

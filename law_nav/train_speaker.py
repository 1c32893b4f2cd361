"""Training a speaker (``law_nav.speaker``) teacher-forced on a follower's fold: ``law-nav train-speaker``.

NLL over the words and an end token, each member keeping its epoch of best validation NLL; the
members are written as ``speaker-NN.pt`` files beside the fold file.
"""
import json
import time
from pathlib import Path

import torch

from law_nav import folds
from law_nav.batch import Data, Table, member_seed
from law_nav.speaker import Speaker, SpeakerConfig, save, vocabulary, word_logp


def nll_per_member(model, table, tokens, lengths, rows, actions):
    """Mean NLL per word (the end token included) of a batch, one value per member (M,)."""
    return -word_logp(model, table.features[rows], actions, tokens, lengths).sum(1) / (lengths + 1).sum(1)


def valid_nll(model, table, data, batch=64):
    """Each member's NLL per word on all of ``data`` (M,), in eval mode."""
    model.eval()
    total = torch.zeros(model.members)
    with torch.inference_mode():
        for start in range(0, len(data), batch):
            index = torch.arange(start, min(start + batch, len(data))).expand(model.members, -1)
            tokens, lengths, rows, actions = data.batch(index)
            total -= word_logp(model, table.features[rows], actions, tokens, lengths).sum(1)
    model.train()
    return total / (data.lengths + 1).sum()


def fit(train_set, valid_set, config, members=2, epochs=30, batch=16, lr=1e-3, seed=0,
          patience=3, log=None, quiet=False):
    """Train teacher-forced; return (speaker holding each member's best epoch, vocabulary, meta).

    Each member keeps the epoch of its lowest validation NLL; training ends after ``epochs`` or
    once no member has improved for ``patience`` epochs.
    """
    vocab = vocabulary(train_set)
    config = SpeakerConfig(**{**config, 'vocab_size': len(vocab)})
    table = Table()
    data, valid = Data(train_set, vocab, table), Data(valid_set, vocab, table)
    gens = [torch.Generator().manual_seed(member_seed(seed, m)) for m in range(members)]
    torch.manual_seed(seed)
    model = Speaker(config, members).train()
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    best, since = [float('inf')] * members, 0
    best_state = {k: v.clone() for k, v in model.state_dict().items()}
    meta = [{} for _ in range(members)]
    for epoch in range(1, epochs + 1):
        t0, total = time.time(), 0.0
        batches = data.bucketed(gens, batch)
        for index in batches:
            tokens, lengths, rows, actions = data.batch(index)
            opt.zero_grad()
            loss = nll_per_member(model, table, tokens, lengths, rows, actions).sum()
            loss.backward()
            opt.step()
            total += loss.item() / members
        nll = valid_nll(model, table, valid).tolist()
        since += 1
        for m, v in enumerate(nll):
            if v < best[m]:
                best[m], since = v, 0
                state = model.state_dict()
                for k in best_state:
                    best_state[k][m] = state[k][m]
                meta[m] = {'epoch': epoch, 'valid_nll': v, 'member': m}
        record = {'epoch': epoch, 'loss': total / len(batches), 'valid_nll_members': nll,
                  'seconds': time.time() - t0}
        if log is not None:
            log.write(json.dumps(record) + '\n')
            log.flush()
        if not quiet:
            print(f'epoch {epoch} loss {record["loss"]:.4f} valid nll {sum(nll) / members:.4f} '
                  f'({record["seconds"]:.1f}s)', flush=True)
        if since >= patience:
            break
    model.load_state_dict(best_state)
    return model.eval(), vocab, meta


def write_fold(out, model, vocab, meta, fold):
    """Write ``speaker-NN.pt`` files and the fold file into folder ``out``."""
    out = Path(out)
    for m in range(model.members):
        save(out / f'speaker-{m:02d}.pt', model, m, vocab, {**fold, **meta[m]})
    (out / folds.FOLD_FILE).write_text(json.dumps({**fold, 'members': meta}, indent=1) + '\n')


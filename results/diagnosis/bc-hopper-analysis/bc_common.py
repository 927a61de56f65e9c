"""The pieces bc_fit_compare.py and bc_shift.py share: a demo file's episodes, and BC at table1's cpu settings
([64, 64] relu, lr 1e-4, batch 100, l2 5e-4, ent 1e-3, init log-std -0.5) on one episode, torch seed 0."""
import numpy as np
import torch

from algorithms.bc import bc_loss
from irlbench.data import load_demos
from irlbench.networks import GaussianPolicy


def episodes(path):
    """(observations, actions) per episode (the stored observations hold one extra final row per episode)."""
    d = load_demos(path)
    lengths = d.episode_lengths
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    obs = [np.asarray(d.observations[starts[i] + i: starts[i] + i + lengths[i]]) for i in range(len(lengths))]
    act = [np.asarray(d.actions[starts[i]: starts[i] + lengths[i]]) for i in range(len(lengths))]
    return obs, act


def fit_bc(obs0, act0, env, updates, on_update=None):
    """BC on one episode; on_update(k, policy) after each update k = 1..updates."""
    torch.manual_seed(0)
    pol = GaussianPolicy(11, 3, (64, 64), "relu", squash=False, state_dependent_std=False,
                         action_low=env.action_space.low, action_high=env.action_space.high, init_log_std=-0.5)
    opt = torch.optim.Adam(pol.parameters(), lr=1e-4)
    o0, a0 = torch.as_tensor(obs0, dtype=torch.float32), torch.as_tensor(act0, dtype=torch.float32)
    g = torch.Generator().manual_seed(0)
    for k in range(updates):
        idx = torch.randint(0, len(o0), (100,), generator=g)
        loss, _ = bc_loss(pol, o0[idx], a0[idx], 1e-3, 5e-4)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if on_update is not None:
            on_update(k + 1, pol)
    return pol


def mean_action(pol, obs):
    with torch.no_grad():
        m, _ = pol(torch.as_tensor(obs, dtype=torch.float32), deterministic=True, with_log_prob=False)
    return m.numpy()

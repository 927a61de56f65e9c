"""P2IL: both objectives' losses by hand, and a smoke run."""


import pytest
import torch

from irlbench.run.trainer import run_experiment


def test_p2il_loss_by_hand():
    from irlbench.algorithms.p2il import p2il_loss

    r_pol, r_exp = torch.tensor([1.0, 2.0]), torch.tensor([0.5, 1.5])
    q_pol, y_pol = torch.tensor([0.3, 0.1]), torch.tensor([0.2, 0.4])
    v_exp, y_exp = torch.tensor([1.0, 2.0]), torch.tensor([0.5, 0.5])
    delta = r_pol - q_pol + y_pol
    w = torch.exp(2 * delta) / torch.exp(2 * delta).sum()
    common = -r_exp.mean() + (w * r_pol).sum() + (w * (y_pol - q_pol)).sum() + (v_exp - y_exp).mean()
    chi_expert = (r_exp ** 2).mean() / 2                       # 1 / (4 * 0.5) E_E[r^2]
    chi_both = (torch.cat([r_exp, r_pol]) ** 2).mean() / 2      # on expert and policy rewards
    q_exp = torch.tensor([0.7, -0.2])
    q_both = (torch.cat([q_exp, q_pol]) ** 2).mean() / 2        # the reference's + 1/(4 alpha) E[Q^2] (regularize)
    loss, _ = p2il_loss(r_pol, r_exp, q_pol, y_pol, v_exp, y_exp, tau=2.0, chi_alpha=0.5, regularize=False, q_exp=q_exp)
    assert loss.item() == pytest.approx((common + chi_expert).item(), rel=1e-6)
    loss, _ = p2il_loss(r_pol, r_exp, q_pol, y_pol, v_exp, y_exp, tau=2.0, chi_alpha=0.5, regularize=True, q_exp=q_exp)
    assert loss.item() == pytest.approx((common + chi_both + q_both).item(), rel=1e-6)


def test_p2il_sil_port_loss_by_hand():
    from irlbench.algorithms.p2il import p2il_sil_port_loss

    # combined batch: two expert samples then two policy samples
    r_all = torch.tensor([1.0, 0.5, -0.5, 0.2], requires_grad=True)
    q_all = torch.tensor([3.0, 2.0, 1.0, 0.0], requires_grad=True)
    y_all = torch.tensor([2.5, 1.0, 2.0, -1.0])
    v_exp = torch.tensor([4.0, 2.0])
    loss, _ = p2il_sil_port_loss(r_all, q_all, y_all, r_all[:2], v_exp, gamma=0.9, tau=0.5)
    delta = torch.tensor([0.5, 0.5, 0.5, 0.8])  # |r + y - q|
    w = torch.exp(0.5 * delta) / torch.exp(0.5 * delta).sum()
    expected = -0.75 + (w * delta).sum() + 0.1 * 3.0 + 0.5 * (torch.tensor([1.0, 0.25, 0.25, 0.04]).mean())
    assert loss.item() == pytest.approx(expected.item(), rel=1e-6)
    loss.backward()
    # the reward gets no gradient through the Bellman error: only -E_E[r] and the squared penalty
    want_r = torch.tensor([-0.5, -0.5, 0.0, 0.0]) + r_all.detach() / 4
    assert torch.allclose(r_all.grad, want_r, atol=1e-6)
    # Q is pulled towards r + y with the importance weights (sign of q - (r + y))
    assert torch.allclose(q_all.grad, w * torch.tensor([-1.0, 1.0, -1.0, 1.0]), atol=1e-6)


def test_p2il_smoke_run(results):
    over = {"sac": {"learning_starts": 50, "batch_size": 16, "hidden_sizes": [16, 16]},
            "run": {"chunk": 100, "eval_every": 100, "eval_episodes": 1}}
    _, rows = run_experiment("p2il", "Pendulum-v1", 0, over, 200, "smoke", results, progress=False)
    assert len(rows) == 3

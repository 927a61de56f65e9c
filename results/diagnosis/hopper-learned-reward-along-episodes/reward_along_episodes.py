"""What the final learned rewards of GAIL, DAC, IQ-Learn, ML-IRL, HyPE and AIRL pay along their own episodes and along the demo, on Hopper-v4 (issue 50).

Runs against the frozen worktree of the published runs (code acb5fea; its checkpoints load with that version only):
    cd /work/frozen-acb5fea && OMP_NUM_THREADS=1 .venv/bin/python <this file> <results>/table1-cpu gail:2 gail:3 ...
Per finished run with its final checkpoint: the deterministic policy's first evaluation episode (the evaluator's
seed), the learned reward along it and along the one training demo, the discounted learned return of each
(gamma of the run's SAC), and the same policy's episode with N(0, 0.3^2) action noise (a stumble: it may fall).
For DAC (absorbing states) also what ending is worth: r(s_T, a_T, s_abs) + gamma r(s_abs) / (1 - gamma); for
IQ-Learn what its implicit reward pays for the falling step itself: Q(s_T, a_T) (its target is 0 at a done).
For AIRL the learned reward (reward(): g, the part meant to transfer) is not what its policy maximises: that is the
shaped f = g + gamma h(s') - h(s) (policy_reward), printed beside it as "policy's f" (a falling episode's last step
is left out of f's statistics: its worth is the "ending worth" into s_abs).
With --soft (before the runs), each line is followed by the entropy bonus SAC adds to that reward: -alpha log pi of a
fresh sample of the final policy at each of the rows' states, per step and discounted, and the soft reward r + bonus.
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from irlbench.absorbing import absorbing_state
from irlbench.envs import get_task, make_env
from irlbench.evaluate import EVAL_SEED_BASE
from irlbench.transfer import load_run


def episode(algo, env, seed: int, noise: float = 0.0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    rows: dict[str, list] = {"obs": [], "act": [], "next_obs": [], "true": []}
    terminated = truncated = False
    while not (terminated or truncated):
        act = algo.act(obs, True)
        if noise:
            act = np.clip(act + noise * rng.standard_normal(act.shape), -1.0, 1.0)
        nxt, r, terminated, truncated, _ = env.step(act)
        for k, v in zip(rows, (obs, act, nxt, r)):
            rows[k].append(v)
        obs = nxt
    out = {k: np.asarray(v, dtype=np.float32) for k, v in rows.items()}
    out["terminated"] = np.array(terminated)
    return out


def learned(algo, obs, act, next_obs) -> np.ndarray:
    with torch.no_grad():  # ML-IRL's reward() leaves the graph on
        return algo.reward(torch.as_tensor(obs), torch.as_tensor(act), torch.as_tensor(next_obs)).numpy()


def airl_batch(algo, obs, act, next_obs, raw_act=None) -> dict:
    b = {"obs": torch.as_tensor(algo.agent_obs(obs)), "act": torch.as_tensor(act),
         "next_obs": torch.as_tensor(algo.agent_obs(next_obs)), "terminated": torch.zeros(len(obs))}
    if raw_act is not None:
        b["raw_act"] = torch.as_tensor(raw_act)
    return b


def f_summary(algo, obs, act, next_obs, gamma: float, raw_act=None, sampled: bool = False) -> str:
    """AIRL: its shaped f along live steps (terminated 0: every row continues; the fall is the ending's worth), and
    log pi of the rows' actions under the final policy, whose difference is the discriminator's logit f - log pi.
    sampled: log pi of fresh samples of the policy at the rows' states (what the agent's buffer rows look like)."""
    if algo.name != "airl":
        return ""
    b = airl_batch(algo, obs, act, next_obs, raw_act)
    with torch.no_grad():
        f = algo.policy_reward(b).numpy()
        log_pi = (f - algo.logits(b).numpy())
        if sampled:
            _, log_pi_sample = algo.sac.actor(b["obs"])
    text = (f"; policy's f per step mean {f.mean():.3f} [p10 {np.percentile(f, 10):.3f}, p90 {np.percentile(f, 90):.3f}], "
            f"discounted {discounted(f, gamma):.1f}; log pi of these actions mean {log_pi.mean():.1f} "
            f"[p10 {np.percentile(log_pi, 10):.1f}]")
    if sampled:
        text += f", of fresh samples there {log_pi_sample.mean():.1f}"
    return text + f", logit f - log pi mean {(f - log_pi).mean():.1f}"


def soft_line(algo, obs: np.ndarray, r: np.ndarray, gamma: float) -> str:
    """The entropy bonus -alpha log pi(a|s), a ~ pi, along the rows' states (SAC's soft reward adds it)."""
    with torch.no_grad():
        _, log_pi = algo.sac.actor(torch.as_tensor(algo.agent_obs(obs)))
    bonus = -float(algo.sac.alpha) * log_pi.numpy()
    return (f"    soft: alpha {float(algo.sac.alpha):.3g}, entropy bonus per step mean {bonus.mean():.3f}, discounted "
            f"{discounted(bonus, gamma):.1f}; r + bonus per step mean {(r + bonus).mean():.3f}, discounted "
            f"{discounted(r + bonus, gamma):.1f}")


def discounted(r: np.ndarray, gamma: float) -> float:
    return float((gamma ** np.arange(len(r)) * r).sum())


def ending_value(algo, obs_T: np.ndarray, act_T: np.ndarray, gamma: float) -> tuple[str, float] | None:
    """DAC: r(s_T, a_T, s_abs) + gamma r(s_abs, 0, s_abs) / (1 - gamma); IQ-Learn: r_hat of the done step, Q(s_T, a_T);
    GAIL: None (its last step's reward is r(s_T, a_T) as any other, then 0 after: a done mask)."""
    if algo.name == "iq_learn":
        with torch.no_grad():
            q = algo.sac.critic(torch.as_tensor(obs_T[None]), torch.as_tensor(act_T[None])).mean(0)
        return "the falling step pays", float(q[0])
    if not getattr(algo.cfg, "absorbing", False):
        return None
    s_abs = torch.as_tensor(absorbing_state(algo.obs_dim))[None]
    with torch.no_grad():
        into = algo.policy_reward({"obs": torch.as_tensor(algo.agent_obs(obs_T[None])), "act": torch.as_tensor(act_T[None]),
                                   "next_obs": s_abs, "terminated": torch.zeros(1)})
        stay = algo.policy_reward({"obs": s_abs, "act": torch.zeros(1, algo.ctx.act_dim), "next_obs": s_abs,
                                   "terminated": torch.zeros(1)})
    return "ending worth", float(into[0] + gamma * stay[0] / (1 - gamma))


def main(root: str, runs: list[str], soft: bool = False) -> None:
    env = make_env(get_task("Hopper-v4"))
    for item in runs:
        name, seed = item.split(":")
        torch.manual_seed(0)  # the fresh policy samples of the AIRL and --soft columns: the same on every rerun
        run = load_run(f"{root}/{name}/Hopper-v4/seed{seed}")
        algo, gamma = run.algorithm, run.algorithm.sac.cfg.gamma
        exp = getattr(algo, "expert_flat", algo.expert)  # the ML-IRL family keeps the demo as padded episodes
        absorbing = getattr(algo.cfg, "absorbing", False)
        keep = exp["obs"][:, -1] == 0 if absorbing else torch.ones(len(exp["obs"]), dtype=torch.bool)
        e_obs, e_act, e_next = (exp[k][keep].numpy() for k in ("obs", "act", "next_obs"))
        e_raw = exp["raw_act"][keep].numpy() if "raw_act" in exp else None  # AIRL: the demo actions' tanh preimages
        if absorbing:  # the stored rows carry the indicator; reward() adds it itself
            e_obs, e_next = e_obs[:, :-1], e_next[:, :-1]
            live = e_next.any(1)  # rows into s_abs have next_obs zeroed
            e_obs, e_act, e_next = e_obs[live], e_act[live], e_next[live]
            e_raw = e_raw[live] if e_raw is not None else None
        r_exp = learned(algo, e_obs, e_act, e_next)
        print(f"{name} seed {seed} (gamma {gamma}): expert demo {len(r_exp)} steps, learned r per step mean "
              f"{r_exp.mean():.3f} [p10 {np.percentile(r_exp, 10):.3f}, p90 {np.percentile(r_exp, 90):.3f}], "
              f"discounted {discounted(r_exp, gamma):.1f}" + f_summary(algo, e_obs, e_act, e_next, gamma, e_raw))
        if soft:
            print(soft_line(algo, e_obs, r_exp, gamma))
        for label, noise in (("own", 0.0), ("noisy 0.3", 0.3)):
            ep = episode(algo, env, EVAL_SEED_BASE, noise)
            r = learned(algo, ep["obs"], ep["act"], ep["next_obs"])
            end = ending_value(algo, ep["obs"][-1], ep["act"][-1], gamma) if ep["terminated"] else None
            true_return = float(ep["true"].sum())
            live = slice(0, len(r) - 1 if ep["terminated"] else len(r))
            f_text = f_summary(algo, ep["obs"][live], ep["act"][live], ep["next_obs"][live], gamma, sampled=True)
            print(f"  {label:9s}: {len(r)} steps{' (falls)' if ep['terminated'] else ''}, true return {true_return:.1f}, "
                  f"learned r per step mean {r.mean():.3f} [p10 {np.percentile(r, 10):.3f}, p90 {np.percentile(r, 90):.3f}], "
                  f"discounted {discounted(r, gamma):.1f}" + f_text
                  + (f", {end[0]} {end[1]:.1f}" + (" after" if end[0] == "ending worth" else "") if end else ""),
                  flush=True)
            if soft:
                print(soft_line(algo, ep["obs"], r, gamma), flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    soft = "--soft" in args
    args = [a for a in args if a != "--soft"]
    main(args[0], args[1:], soft)

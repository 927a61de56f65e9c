"""`irlbench inspect`: what a finished run's learned reward pays along its own policy's episodes and along the
demos it was handed.

A method that imitates poorly either learned a reward that ranks the demos first and its policy has not reached
them (a policy-optimisation gap: more steps, a steadier learner), or a reward that pays its own episodes as much
or more (a reward gap: nothing pulls the policy toward the demos). The final policy's evaluation episodes (the
evaluator's own: its seeds, deterministic actions, lock-step as the trainer runs them, so their score is the
run's last evaluation) are read step by step; per step and discounted (the run's gamma), the learned reward along
them and along the demos; and what ending an episode is worth to the reward (a done mask: 0 after; absorbing
states: what the method learned for them, counted into the discounted sum). A move that ends an episode is read as
the method's training reads it (DAC's move into s_abs, IQ-Learn's Q without a next value). The verdict compares the discounted
returns, the objective the policy maximises. Measured this way on Hopper (issue 50): GAIL's standing policies earn
~0 per step against 6.7 on the demo, IQ-Learn's falling gaits earn more than the demo, ML-IRL's less.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from irlbench.common.errors import UserError
from irlbench.core.algorithm import Algorithm, with_termination_rewards
from irlbench.data.evaluate import evaluate
from irlbench.run.build import LoadedRun, load_run
from irlbench.run.folder import RunFolder


@dataclass(frozen=True)
class RewardAlong:
    """A learned reward along a set of episodes."""

    steps: int
    per_step: float        # mean over every step
    p10: float
    p90: float
    discounted: float      # mean over episodes of sum_t gamma^t r_t

    def text(self) -> str:
        """One line of the report."""
        return (f"learned reward per step {self.per_step:.3f} (p10 {self.p10:.3f}, p90 {self.p90:.3f}), "
                f"discounted {self.discounted:.1f} per episode")


def reward_along(rewards: list[np.ndarray], gamma: float, endings: np.ndarray | None = None) -> RewardAlong:
    """RewardAlong of per-episode reward arrays; `endings`: what each episode's end is worth after its last step
    (discounted into its return; None: 0, a done mask)."""
    flat = np.concatenate(rewards)
    discounted = [float((gamma ** np.arange(len(r)) * r).sum()) for r in rewards]
    if endings is not None:
        discounted = [d + gamma ** len(r) * float(e) for d, r, e in zip(discounted, rewards, endings)]
    return RewardAlong(len(flat), float(flat.mean()), float(np.percentile(flat, 10)), float(np.percentile(flat, 90)),
                       float(np.mean(discounted)))


def learns_a_reward(algo: Algorithm) -> bool:
    """Whether the method defines a reward of its own (learned or implied) that `inspect` can read."""
    return type(algo).reward is not Algorithm.reward


def learned_rewards(algo: Algorithm, episodes: list[dict[str, np.ndarray]]) -> list[np.ndarray]:
    """The algorithm's reward r(s, a, s') of every step of each episode."""
    out = []
    with torch.no_grad():
        for ep in episodes:
            r = algo.reward(torch.as_tensor(ep["obs"], dtype=torch.float32),
                            torch.as_tensor(ep["act"], dtype=torch.float32),
                            torch.as_tensor(ep["next_obs"], dtype=torch.float32))
            out.append(r.detach().numpy().astype(np.float64).reshape(-1))
    return out


def demo_episodes(algo: Algorithm) -> tuple[list[dict[str, np.ndarray]], np.ndarray]:
    """The demos the run was handed, one dict of obs / act / next_obs per episode, and whether each ended by
    termination."""
    demos = algo.ctx.expert_demos
    if demos.actions is None:
        raise UserError("the run's demos hold no actions (learning from observation): its reward reads (s, s'); "
                        "inspect reads rewards of (s, a, s') only")
    flat, ends = demos.transitions(), np.cumsum(demos.episode_lengths)
    starts = np.concatenate([[0], ends[:-1]])
    episodes = [{k: flat[k][a:b] for k in ("obs", "act", "next_obs")} for a, b in zip(starts, ends)]
    return episodes, np.asarray(flat["terminated"], dtype=bool)[ends - 1]


def policy_episodes(run: LoadedRun, n: int) -> tuple[list[dict[str, np.ndarray]], np.ndarray, np.ndarray]:
    """The final policy's first `n` evaluation episodes (the trainer's evaluator and lock-step), recorded step by
    step: the episodes, their true returns and whether each ended by termination."""
    built = run.built
    assert built is not None  # load_run always builds
    rows: dict[int, dict[str, list]] = {}
    terminated = np.zeros(n, dtype=bool)

    def record(i: int, obs, action, next_obs, done: bool) -> None:
        ep = rows.setdefault(i, {"obs": [], "act": [], "next_obs": []})
        for key, value in (("obs", obs), ("act", action), ("next_obs", next_obs)):
            ep[key].append(np.asarray(value, dtype=np.float32).reshape(-1))
        terminated[i] = done

    # the trainer's lock-step envs, blocks of run.eval_episodes: a batch's size changes the last float bits of the
    # actions, which a task like Hopper amplifies, so only the trainer's blocks reproduce its evaluation
    result = evaluate(run.algorithm.act, built.eval_env, n, deterministic=True, envs=built.eval_envs, on_step=record)
    episodes = [{k: np.stack(v) for k, v in rows[i].items()} for i in range(n)]
    return episodes, result.returns, terminated


def with_endings(algo: Algorithm, episodes: list[dict[str, np.ndarray]], rewards: list[np.ndarray],
                 terminated: np.ndarray) -> tuple[list[np.ndarray], float | None]:
    """Each episode's learned rewards with its end read as the method's training reads it, and the reward of each
    step after a termination (None: 0, a done mask, or no episode terminated). Where the method has a reward of its
    own for a move that ends the episode (Algorithm.termination_reward: DAC's r(s_T, a_T, s_abs), IQ-Learn's Q(s_T,
    a_T)), it replaces that last move's r(s_T, a_T, s_{T+1}); the steps after pay the absorbing state's reward."""
    last = {k: torch.as_tensor(np.stack([ep[k][-1] for ep in episodes]), dtype=torch.float32) for k in ("obs", "act")}
    last_rewards = torch.as_tensor(np.array([r[-1] for r in rewards], dtype=np.float64))
    read, stay = with_termination_rewards(algo, last_rewards, last["obs"], last["act"],
                                          torch.as_tensor(np.asarray(terminated, dtype=bool)))
    if read is last_rewards:  # no episode terminated, or the method's end is a done mask
        return rewards, None
    out = [r.copy() for r in rewards]
    for episode_rewards, value in zip(out, read.numpy()):
        episode_rewards[-1] = value
    return out, stay


def ending_worth(terminated: np.ndarray, stay: float | None, gamma: float) -> np.ndarray | None:
    """What the steps after each episode's last are worth, sum_k gamma^k stay = stay / (1 - gamma) for a terminated
    episode, 0 for one cut by the time limit (reward_along discounts it from step T); None: 0 after every one."""
    return None if stay is None else np.where(terminated, stay / (1 - gamma), 0.0)


def read_along(algo: Algorithm, episodes: list[dict[str, np.ndarray]], terminated: np.ndarray,
               gamma: float) -> tuple[RewardAlong, float | None]:
    """The learned reward along episodes, their ends read as the method's training reads them, and the reward of
    each step at its absorbing state (None: 0 after, a done mask)."""
    rewards, stay = with_endings(algo, episodes, learned_rewards(algo, episodes), terminated)
    return reward_along(rewards, gamma, ending_worth(terminated, stay, gamma)), stay


def inspect_run(folder: str | Path, n_episodes: int = 10) -> str:
    """The report `irlbench inspect` prints for a finished run folder."""
    if n_episodes < 1:
        raise UserError(f"--episodes must be a positive integer, got {n_episodes}")
    rf = RunFolder(folder)
    run = load_run(folder)
    built = run.built
    assert built is not None
    gamma = float(rf.config()["sac"]["gamma"])
    episodes, returns, terminated = policy_episodes(run, n_episodes)
    lengths = np.array([len(ep["obs"]) for ep in episodes])
    score, k = "", built.run.eval_episodes
    if built.expert_return is not None and built.random_return is not None:
        norm = (returns - built.random_return) / (built.expert_return - built.random_return)
        first = f"; its first {k}, the run's last evaluation: {norm[:k].mean():.3f}" if n_episodes > k else ""
        score = f"normalised {norm.mean():.3f} ({norm.min():.3f}..{norm.max():.3f}{first}), "
    lines = [f"{run.algo_name} on {run.task_name}, seed {run.seed} ({rf.path}; its final checkpoint; gamma {gamma})",
             f"its policy, {n_episodes} evaluation episode{'s' if n_episodes > 1 else ''} (the evaluator's seeds, "
             f"deterministic): {score}true return {returns.mean():.1f}; {int(terminated.sum())} end by termination; "
             f"lengths {lengths.min()}..{lengths.max()}"]
    if not learns_a_reward(run.algorithm):
        return "\n".join(lines + [f"{run.algo_name} learns no reward: nothing more to read"]) + "\n"
    own, stay = read_along(run.algorithm, episodes, terminated, gamma)
    demo_eps, demo_ended = demo_episodes(run.algorithm)
    demo, _ = read_along(run.algorithm, demo_eps, demo_ended, gamma)
    ending = ("ending is worth 0 after (a done mask)" if stay is None else
              f"ending is worth {stay / (1 - gamma):.1f} after the last step (its learned absorbing state pays "
              f"{stay:.3f} a step; in the discounted sum)")
    lines += [f"  along them: {own.text()}; {ending}",
              f"the demos it was handed ({len(demo_eps)} episode{'s' if len(demo_eps) > 1 else ''}, {demo.steps} "
              f"steps): {demo.text()}"]
    if demo.discounted > own.discounted:
        verdict = (f"the reward ranks the demos above the policy's own episodes (discounted {demo.discounted:.1f} "
                   f"against {own.discounted:.1f}; per step {demo.per_step:.3f} against {own.per_step:.3f}): it points "
                   "toward them, and the policy has not reached them")
    else:  # the policy's own numbers first, as the sentence names them first
        verdict = (f"the reward ranks the policy's own episodes as high as the demos or higher (discounted "
                   f"{own.discounted:.1f} against {demo.discounted:.1f} on the demos; per step {own.per_step:.3f} "
                   f"against {demo.per_step:.3f}): nothing in it pulls the policy toward them")
    return "\n".join(lines + [verdict]) + "\n"

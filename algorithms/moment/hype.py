"""HyPE (Ren, Swamy et al., ICML 2024): moment matching whose SAC minibatches mix in expert
transitions (relabelled with -f like the learner's), the expert share annealed by `hybrid_schedule`.

Deviations from the reference: as MM (irlbench's SAC); the expert share follows garage's
HybridReplayBuffer._get_ratio schedule exactly. The default schedule is garage's Hopper one (jren03/garage
config/overrides/model_free_hopper.yaml; hype.yaml holds its Walker2d/Ant ones). The PIRO authors' harness
(PolynomialTime/PIRO 689bf3f, baselines/HyPE/garage/config/overrides/model_free_*.yaml) set
[[0.2, 0.2, 900000], [0.2, 0.1, 3000000]] for every task: tables/table1.yaml runs that.
"""

from dataclasses import dataclass

import torch

from irlbench.algorithms.moment.core import MomentConfig, MomentMatching, hybrid_ratio


@dataclass(frozen=True)
class HyPEConfig(MomentConfig):
    # expert share of each SAC minibatch: (start, end, until update t) pieces, linear within each (garage's
    # HybridReplayBuffer._get_ratio; Hopper's; Walker2d/Ant: see hype.yaml)
    hybrid_schedule: tuple[tuple[float, float, int], ...] = ((0.2, 0.1, 200_000), (0.1, 0.01, 1_000_000))


class HyPE(MomentMatching):
    name = "hype"
    Config = HyPEConfig

    def update(self) -> dict:
        """SAC's step on a minibatch whose expert share follows the schedule, all of it relabelled with -f."""
        sac = self.sac
        B = sac.cfg.batch_size
        n_exp = int(round(B * hybrid_ratio(self.cfg.hybrid_schedule, sac.n_updates)))
        batch = sac.buffer.sample(B - n_exp, sac.generator)
        if n_exp:
            idx = torch.randint(0, len(self.hybrid_expert["obs"]), (n_exp,), generator=sac.generator)
            batch = {k: torch.cat([v, self.hybrid_expert[k][idx]]) for k, v in batch.items()}
        return sac.update(batch, self.policy_reward)

    @property
    def hybrid_expert(self) -> dict:
        """The demos as SAC batch rows (their env reward is replaced by -f like every other row's)."""
        if not hasattr(self, "_hybrid_expert"):
            t = self.ctx.expert_demos.transitions()
            self._hybrid_expert = {"obs": torch.as_tensor(t["obs"]), "act": torch.as_tensor(t["act"]),
                                   "next_obs": torch.as_tensor(t["next_obs"]),
                                   "env_reward": torch.as_tensor(t["rew"], dtype=torch.float32),
                                   "terminated": torch.as_tensor(t["terminated"], dtype=torch.float32)}
        return self._hybrid_expert

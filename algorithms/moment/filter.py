"""FILTER (Swamy et al., ICML 2023): moment matching with training episodes reset to expert states
(probability `reset_prob`, from the demos' qpos/qvel), which cuts the exploration the learner needs.

Deviations from the reference (garage's ResetWrapper): the learner samples that train f come from a
fresh env without resets (as fast_irl's filt.py); garage collects them in the reset env. Otherwise as MM.
"""

from dataclasses import dataclass
from typing import ClassVar

from irlbench.algorithms.moment.core import MomentConfig, MomentMatching
from irlbench.common.errors import UserError
from irlbench.common.seeding import numpy_generator
from irlbench.envs.expert_reset import ExpertStateReset


@dataclass(frozen=True)
class FilterConfig(MomentConfig):
    reset_prob: float = 0.5            # probability that a training episode starts from an expert state


class FILTER(MomentMatching):
    name = "filter"
    Config = FilterConfig
    needs_sim_state = True  # training episodes reset to expert states
    supports_discrete = False
    discrete_refusal = "it resets training episodes to the demos' MuJoCo states, which a Discrete task's env does not restore"
    checkpointed: ClassVar[tuple[str, ...]] = ("resets",)

    def __init__(self, cfg: FilterConfig, ctx):
        demos = ctx.expert_demos
        if demos.qpos is None:
            raise UserError(f"{self.name} resets to expert states, but the {ctx.task.name} demos hold no simulator "
                            f"states (qpos/qvel); re-roll them with `irlbench expert --env {ctx.task.name} --rollout-only`")
        self.resets = ExpertStateReset(ctx.env, demos.qpos, demos.qvel, cfg.reset_prob,
                                       numpy_generator(ctx.seed, "expert_resets"))
        super().__init__(cfg, ctx, env=self.resets)

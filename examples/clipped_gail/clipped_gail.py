"""A method from outside irlbench: GAIL whose policy reward is clipped at `reward_clip`.

-log(1 - D) grows without bound as the discriminator grows sure of a sample, so a few agent transitions
that look like the expert's can dominate SAC's targets; the clip caps that (the idea of clipped rewards in
DQN, on GAIL's reward). The file holds only what differs from GAIL: a config with one more field and the
reward; the SAC backend, data, trainer, evaluator and checkpoints are irlbench's.

Use it without installing anything:

    PYTHONPATH=examples/clipped_gail IRLBENCH_PLUGINS=clipped_gail irlbench run --algo clipped_gail --env Pendulum-v1

or from an installed package, with an entry point in its pyproject.toml:

    [project.entry-points."irlbench.algorithms"]
    clipped_gail = "clipped_gail:register_all"
"""

from dataclasses import dataclass
from pathlib import Path

import torch

from irlbench.algorithms.adversarial.core import reward_from_logits
from irlbench.algorithms.adversarial.gail import GAIL, GAILConfig
from irlbench.common.config import positive
from irlbench.core.registry import ALGORITHMS, register


@dataclass(frozen=True)
class ClippedGAILConfig(GAILConfig):
    reward_clip: float = 5.0  # upper bound of the policy reward -log(1 - D)

    def __post_init__(self):
        positive("clipped_gail", reward_clip=self.reward_clip)


class ClippedGAIL(GAIL):
    name = "clipped_gail"
    Config = ClippedGAILConfig

    def policy_reward(self, b: dict) -> torch.Tensor:
        return reward_from_logits(self.logits(b), self.cfg.reward_type).clamp(max=self.cfg.reward_clip)


def register_all() -> None:
    """Register the method (idempotent: an entry point and IRLBENCH_PLUGINS may both name it)."""
    if "clipped_gail" not in ALGORITHMS:
        register("clipped_gail", ClippedGAIL, "GAIL with its policy reward -log(1-D) clipped (an external example)",
                 yaml_path=Path(__file__).with_name("clipped_gail.yaml"))


register_all()

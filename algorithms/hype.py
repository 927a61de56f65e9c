"""HyPE (Ren, Swamy et al., ICML 2024): moment matching whose SAC minibatches mix in expert
transitions (relabelled with -f like the learner's), the expert share annealed by `hybrid_schedule`.

Deviations from the reference: as MM (irlbench's SAC); the expert share follows garage's
HybridReplayBuffer._get_ratio schedule exactly.
"""

from dataclasses import dataclass

from irlbench.moment import MomentConfig, MomentMatching


@dataclass(frozen=True)
class HyPEConfig(MomentConfig):
    hybrid: bool = True


class HyPE(MomentMatching):
    name = "hype"
    Config = HyPEConfig

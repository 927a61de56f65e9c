"""FILTER (Swamy et al., ICML 2023): moment matching with training episodes reset to expert states
(probability `reset_prob`, from the demos' qpos/qvel), which cuts the exploration the learner needs.

Deviations from the reference (garage's ResetWrapper): the learner samples that train f come from a
fresh env without resets (as fast_irl's filt.py); garage collects them in the reset env. Otherwise as MM.
"""

from dataclasses import dataclass

from irlbench.moment import MomentConfig, MomentMatching


@dataclass(frozen=True)
class FilterConfig(MomentConfig):
    reset_prob: float = 0.5


class FILTER(MomentMatching):
    name = "filter"
    Config = FilterConfig

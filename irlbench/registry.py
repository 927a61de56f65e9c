"""Algorithm names -> classes, imported lazily so `irlbench list` stays instant."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from irlbench.errors import UserError, did_you_mean


@dataclass(frozen=True)
class AlgorithmEntry:
    name: str
    target: str  # "module:Class"
    summary: str
    tabular: bool = False  # runs only on tasks with an exact tabular MDP (the grid world)
    needs_sim_state: bool = False  # needs MuJoCo states (qpos, qvel) in the demos
    lfo: bool = False  # can learn from observation (`--set lfo=true`: demos without actions)
    yaml_of: str | None = None  # a variant: this algorithm's YAML (its per-task blocks) under `preset`
    preset: dict = field(default_factory=dict)  # the variant's own settings, over that YAML's default block


ALGORITHMS: dict[str, AlgorithmEntry] = {
    e.name: e
    for e in [
        AlgorithmEntry("bc", "irlbench.algorithms.bc:BC",
                       "Behavioural cloning: Gaussian MLP policy, negative log-likelihood of expert actions"),
        AlgorithmEntry("sac", "irlbench.algorithms.sac_rl:SACRL",
                       "SAC on the true reward (the RL reference), or on a frozen learned reward (reward_from; transfer)"),
        AlgorithmEntry("dagger", "irlbench.algorithms.dagger:DAgger",
                       "DAgger: the task's expert labels learner-visited states, beta schedule, BC on the aggregate"),
        AlgorithmEntry("gail", "irlbench.algorithms.gail:GAIL",
                       "GAIL: discriminator D(s,a) by BCE, policy reward -log(1-D) (selectable), on SAC", lfo=True),
        AlgorithmEntry("airl", "irlbench.algorithms.airl:AIRL",
                       "AIRL: f = g + gamma h(s') - h(s), D = exp(f)/(exp(f)+pi); recovered reward g"),
        AlgorithmEntry("csil", "irlbench.algorithms.csil:CSIL",
                       "CSIL: BC-pretrained policy, coherent reward alpha(log pi_BC - log p), SAC with reward refinement"),
        AlgorithmEntry("dac", "irlbench.algorithms.dac:DAC",
                       "DAC: off-policy discriminator, gradient penalty, absorbing states, on SAC", lfo=True),
        AlgorithmEntry("iq_learn", "irlbench.algorithms.iq_learn:IQLearn",
                       "IQ-Learn: inverse soft-Q critic objective with chi^2 regulariser (v0 / value)"),
        AlgorithmEntry("mm", "irlbench.algorithms.mm:MM",
                       "Moment matching: IPM critic f(s,a) as cost, gradient penalty 0.4, OAdam"),
        AlgorithmEntry("filter", "irlbench.algorithms.filter:FILTER",
                       "FILTER: moment matching with resets to expert states (needs qpos/qvel demos)",
                       needs_sim_state=True),
        AlgorithmEntry("hype", "irlbench.algorithms.hype:HyPE",
                       "HyPE: moment matching with expert transitions mixed into SAC minibatches"),
        AlgorithmEntry("p2il", "irlbench.algorithms.p2il:P2IL",
                       "P2IL: explicit reward + importance-weighted logistic Bellman error on IQ-Learn's critic"),
        AlgorithmEntry("ml_irl", "irlbench.algorithms.ml_irl:MLIRL",
                       "Maximum-likelihood IRL: reward step T(E_pi r - E_E r) between SAC phases", lfo=True),
        AlgorithmEntry("f_irl", "irlbench.algorithms.f_irl:FIRL",
                       "f-IRL: state-marginal matching, density-ratio discriminator + covariance gradient (fkl/rkl/js)", lfo=True),
        AlgorithmEntry("rank_pal", "irlbench.algorithms.rank_game:RankPAL",
                       "rank-game, policy as leader: reward fitted to convergence on the latest ranking data", lfo=True),
        AlgorithmEntry("rank_ral", "irlbench.algorithms.rank_game:RankRAL",
                       "rank-game, reward as leader: reward updated slowly on all past ranking data", lfo=True),
        AlgorithmEntry("maxent_irl", "irlbench.algorithms.maxent_irl:MaxEntIRL",
                       "Tabular maximum causal entropy IRL with the exact gradient (grid world)", tabular=True),
        AlgorithmEntry("apprenticeship", "irlbench.algorithms.apprenticeship:Apprenticeship",
                       "Tabular apprenticeship learning, Abbeel-Ng projection method (grid world)", tabular=True),
        AlgorithmEntry("trro", "irlbench.algorithms.trro:TRRO",
                       "Trust Region Reward Optimization: PIRO's exact tabular form, bound C or adaptive mu (grid world)", tabular=True),
        AlgorithmEntry("ml_irl_tabular", "irlbench.algorithms.ml_irl_tabular:TabularMLIRL",
                       "Tabular ML-IRL: reward step between partial soft policy iterations (grid world)", tabular=True),
        AlgorithmEntry("piro", "irlbench.algorithms.piro:PIRO",
                       "Proximal Inverse Reward Optimization: ML-IRL step + adaptive proximal penalty mu||r - r_old||", lfo=True),
        # the code behind the paper's PIRO numbers (PolynomialTime/PIRO trainPIRO.py): penalty identically
        # zero, 1 reward step, and the reference's three quirks
        AlgorithmEntry("piro_released", "irlbench.algorithms.piro:PIRO",
                       "PIRO as released (the paper's numbers): penalty identically 0, 1 reward step, reference quirks",
                       lfo=True, yaml_of="piro",
                       preset={"variant": "as_released", "reward_steps": 1, "reward_first_linear": True,
                               "agent_pair_offbyone": True, "collect_ignore_done": True}),
    ]
}


def lfo_names() -> list[str]:
    """The methods that can learn from observation (no demo actions)."""
    return sorted(n for n, e in ALGORITHMS.items() if e.lfo)


def algorithm_names(include_tabular: bool = True) -> list[str]:
    return sorted(n for n, e in ALGORITHMS.items() if include_tabular or not e.tabular)


def get_algorithm_entry(name: str) -> AlgorithmEntry:
    if name not in ALGORITHMS:
        raise UserError(
            f"unknown algorithm {name!r}{did_you_mean(name, algorithm_names())}; "
            f"accepted: {', '.join(algorithm_names())}"
        )
    return ALGORITHMS[name]


def load_algorithm_class(name: str) -> type:
    module_name, class_name = get_algorithm_entry(name).target.split(":")
    return getattr(importlib.import_module(module_name), class_name)

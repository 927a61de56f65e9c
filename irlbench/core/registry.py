"""Algorithm names -> classes, imported when first needed (a method's capabilities are its class's).

Methods from outside the package register here too, three ways: `register(...)` from Python; a module
named in the environment variable IRLBENCH_PLUGINS (comma-separated; imported when the registry loads, in
every process, sweep workers included) that calls `register`; or an installed package's entry point in the
group `irlbench.algorithms` (the loaded object is called when it is callable, e.g. a `register_all`
function; a module that registers on import works as well). examples/clipped_gail/ shows one.
"""

from __future__ import annotations

import importlib
import os
import re
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING

from irlbench.common.errors import UserError, did_you_mean, one_line

if TYPE_CHECKING:  # the classes are imported lazily, when a method runs
    from irlbench.core.algorithm import Algorithm


@dataclass(frozen=True)
class AlgorithmEntry:
    """A registered name. What the method can do (learn from observation, tabular, needs simulator states, discrete
    actions) is declared on its class (Algorithm.supports_lfo, .tabular, .needs_sim_state, .supports_discrete) and
    read from there."""

    name: str
    target: str  # "module:Class"
    summary: str
    yaml_of: str | None = None  # a variant: this algorithm's YAML (its per-task blocks) under `preset`
    preset: dict = field(default_factory=dict)  # the variant's own settings, over that YAML's default block
    yaml_path: str | None = None  # a method from outside the package: its YAML (default: <name>.yaml beside its module)
    # the pin budget of a method added after the table in irlbench/suite/pins.py: (task, env steps[, overrides]), where
    # it reaches pins.FLOOR normalised on the pinned seeds (its pins run in `make test-all`)
    pin: tuple | None = None

    def load_class(self) -> type[Algorithm]:
        """The class, imported on first use (cached by the import system)."""
        module_name, class_name = self.target.split(":")
        return getattr(importlib.import_module(module_name), class_name)

    @property
    def lfo(self) -> bool:
        """Can it learn from observation (its class's supports_lfo)?"""
        return bool(self.load_class().supports_lfo)

    @property
    def tabular(self) -> bool:
        """Does it run only on exact tabular tasks (its class's tabular)?"""
        return bool(self.load_class().tabular)

    @property
    def needs_sim_state(self) -> bool:
        """Does it need simulator states in the demos (its class's needs_sim_state)?"""
        return bool(self.load_class().needs_sim_state)

    @property
    def discrete(self) -> bool:
        """Does it run on a Discrete action space (its class's supports_discrete)?"""
        return bool(self.load_class().supports_discrete)


ALGORITHMS: dict[str, AlgorithmEntry] = {
    e.name: e
    for e in [
        AlgorithmEntry("bc", "irlbench.algorithms.bc:BC",
                       "Behavioural cloning: Gaussian MLP policy, negative log-likelihood of expert actions"),
        AlgorithmEntry("sac", "irlbench.algorithms.sac_rl:SACRL",
                       "SAC on the true reward (the RL reference), or on a frozen learned reward (reward_from; transfer)"),
        AlgorithmEntry("dagger", "irlbench.algorithms.dagger:DAgger",
                       "DAgger: the task's expert labels learner-visited states, beta schedule, BC on the aggregate"),
        AlgorithmEntry("gail", "irlbench.algorithms.adversarial.gail:GAIL",
                       "GAIL: discriminator D(s,a) by BCE, policy reward -log(1-D) (selectable), on SAC"),
        AlgorithmEntry("airl", "irlbench.algorithms.adversarial.airl:AIRL",
                       "AIRL: f = g + gamma h(s') - h(s), D = exp(f)/(exp(f)+pi); recovered reward g"),
        AlgorithmEntry("csil", "irlbench.algorithms.csil:CSIL",
                       "CSIL: BC-pretrained policy, coherent reward alpha(log pi_BC - log p), SAC with reward refinement"),
        AlgorithmEntry("dac", "irlbench.algorithms.adversarial.dac:DAC",
                       "DAC: off-policy discriminator, gradient penalty, absorbing states, on SAC"),
        AlgorithmEntry("sqil", "irlbench.algorithms.sqil:SQIL",
                       "SQIL: SAC on balanced batches, demos at reward 1 and agent transitions at 0 (no learned reward)",
                       pin=("Pendulum-v1", 6000)),  # seeds 0/1: 0.94 from 3000 / 0.90 at 4000, 0.94 from 5000
        AlgorithmEntry("iq_learn", "irlbench.algorithms.iq_learn:IQLearn",
                       "IQ-Learn: inverse soft-Q critic objective with chi^2 regulariser (v0 / value)"),
        AlgorithmEntry("mm", "irlbench.algorithms.moment.mm:MM",
                       "Moment matching: IPM critic f(s,a) as cost, gradient penalty 0.4, OAdam"),
        AlgorithmEntry("filter", "irlbench.algorithms.moment.filter:FILTER",
                       "FILTER: moment matching with training episodes reset to expert states"),
        AlgorithmEntry("hype", "irlbench.algorithms.moment.hype:HyPE",
                       "HyPE: moment matching with expert transitions mixed into SAC minibatches"),
        AlgorithmEntry("p2il", "irlbench.algorithms.p2il:P2IL",
                       "P2IL: explicit reward + importance-weighted Bellman error on the soft-Q critic (objective sil_port | official)"),
        AlgorithmEntry("ml_irl", "irlbench.algorithms.irl.ml_irl:MLIRL",
                       "Maximum-likelihood IRL: reward step T(E_pi r - E_E r) between SAC phases"),
        AlgorithmEntry("f_irl", "irlbench.algorithms.irl.f_irl:FIRL",
                       "f-IRL: state-marginal matching, density-ratio discriminator + covariance gradient (fkl/rkl/js)"),
        AlgorithmEntry("rank_pal", "irlbench.algorithms.irl.rank_game:RankPAL",
                       "rank-game, policy as leader: reward fitted to convergence on the latest ranking data"),
        AlgorithmEntry("rank_ral", "irlbench.algorithms.irl.rank_game:RankRAL",
                       "rank-game, reward as leader: reward updated slowly on all past ranking data"),
        AlgorithmEntry("maxent_irl", "irlbench.algorithms.tabular.maxent_irl:MaxEntIRL",
                       "Tabular maximum causal entropy IRL with the exact gradient"),
        AlgorithmEntry("apprenticeship", "irlbench.algorithms.tabular.apprenticeship:Apprenticeship",
                       "Tabular apprenticeship learning, Abbeel-Ng projection method"),
        AlgorithmEntry("trro", "irlbench.algorithms.tabular.trro:TRRO",
                       "Trust Region Reward Optimization: PIRO's exact tabular form, bound C or adaptive mu"),
        AlgorithmEntry("ml_irl_tabular", "irlbench.algorithms.tabular.ml_irl_tabular:TabularMLIRL",
                       "Tabular ML-IRL: reward step between partial soft policy iterations"),
        AlgorithmEntry("piro", "irlbench.algorithms.irl.piro:PIRO",
                       "Proximal Inverse Reward Optimization: ML-IRL step + adaptive proximal penalty mu||r - r_old||"),
        # the code behind the paper's PIRO numbers (PolynomialTime/PIRO trainPIRO.py): penalty identically
        # zero, 1 reward step, and the reference's three quirks
        AlgorithmEntry("piro_released", "irlbench.algorithms.irl.piro:PIRO",
                       "PIRO as released (the paper's numbers): penalty identically 0, 1 reward step, reference quirks",
                       yaml_of="piro",
                       preset={"variant": "as_released", "reward_steps": 1, "reward_first_linear": True,
                               "agent_pair_offbyone": True, "collect_ignore_done": True}),
    ]
}


def source_file(entry: AlgorithmEntry) -> str:
    """The file that holds a registered method, as a path in the repository (algorithms/... for built-ins)."""
    module = entry.target.split(":")[0]
    if module.startswith("irlbench.algorithms."):
        return "algorithms/" + module.removeprefix("irlbench.algorithms.").replace(".", "/") + ".py"
    return module.replace(".", "/") + ".py"


def methods_markdown() -> str:
    """The README's table of methods, generated from the registry (`irlbench list --markdown`)."""
    rows = ["| name | what | file |", "|---|---|---|"]
    for name in sorted(ALGORITHMS):
        e = ALGORITHMS[name]
        tags = [t for t, on in (("LfO", e.lfo), ("tabular: grid world", e.tabular), ("needs qpos/qvel demos", e.needs_sim_state),
                                ("discrete actions too", e.discrete),
                                (f"variant of {e.yaml_of}", e.yaml_of)) if on]
        what = e.summary.replace("|", "\\|") + (f" ({', '.join(tags)})" if tags else "")
        rows.append(f"| `{name}` | {what} | `{source_file(e)}` |")
    return "\n".join(rows) + "\n"


def lfo_names() -> list[str]:
    """The methods that can learn from observation (no demo actions)."""
    return sorted(n for n, e in ALGORITHMS.items() if e.lfo)


def algorithm_names(include_tabular: bool = True) -> list[str]:
    """The registered names, sorted (optionally without the tabular methods)."""
    return sorted(n for n, e in ALGORITHMS.items() if include_tabular or not e.tabular)


def get_algorithm_entry(name: str) -> AlgorithmEntry:
    """The registry entry of `name` (an unknown name: a one-line error listing the accepted)."""
    if name not in ALGORITHMS:
        raise UserError(
            f"unknown algorithm {name!r}{did_you_mean(name, algorithm_names())}; "
            f"accepted: {', '.join(algorithm_names())}"
        )
    return ALGORITHMS[name]


def load_algorithm_class(name: str) -> type[Algorithm]:
    """The algorithm class of `name`, imported on first use."""
    return get_algorithm_entry(name).load_class()


PLUGIN_GROUP = "irlbench.algorithms"   # entry-point group of installed packages that bring methods
PLUGIN_ENV = "IRLBENCH_PLUGINS"        # comma-separated modules imported at registry load


def register(name: str, target: str | type, summary: str, *, yaml_path: str | Path | None = None,
             replace: bool = False) -> AlgorithmEntry:
    """Add a method from outside the package: `target` its class (or "module:Class"), `yaml_path` its YAML in
    algorithms/<algo>.yaml's format (a default: block and per-task blocks). What it can do is declared on the
    class (supports_lfo, tabular, needs_sim_state). Built-in names are refused unless `replace`."""
    if not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        raise UserError(f"algorithm name {name!r} must be lower-case letters, digits and '_' (a CLI and folder name)")
    if name in ALGORITHMS and not replace:
        raise UserError(f"algorithm {name!r} is already registered ({ALGORITHMS[name].target}); pick another name")
    if isinstance(target, type):
        target = f"{target.__module__}:{target.__qualname__}"
    if yaml_path is not None and not Path(yaml_path).is_file():
        raise UserError(f"{name}: its YAML {yaml_path} does not exist")
    entry = AlgorithmEntry(name, target, summary, yaml_path=None if yaml_path is None else str(Path(yaml_path).resolve()))
    ALGORITHMS[name] = entry
    return entry


def _load_plugins() -> None:
    """Import the modules of IRLBENCH_PLUGINS and load the entry points of the irlbench.algorithms group; a
    plugin that fails to load is a one-line error naming it."""
    for module in filter(None, (m.strip() for m in os.environ.get(PLUGIN_ENV, "").split(","))):
        try:
            importlib.import_module(module)
        except Exception as exc:
            raise UserError(f"{PLUGIN_ENV}: cannot import {module!r} ({one_line(exc)})") from None
    for point in entry_points(group=PLUGIN_GROUP):
        try:
            loaded = point.load()
            if callable(loaded):
                loaded()
        except UserError:
            raise
        except Exception as exc:
            raise UserError(f"entry point {point.name} = {point.value} ({PLUGIN_GROUP}): {one_line(exc)}") from None


_load_plugins()

"""Regression at learning budgets: re-run every pin (algorithm x seed) and compare with results/pinned/scores.json.

Each pin sits at a budget where its method has learned (normalised >= pins.FLOOR on every pinned seed), so
the test checks two things: the method still learns (the floor) and it learns the same way (the pinned
value within pins.TOLERANCE). `irlbench pin --update` wrote the file; see irlbench/suite/pins.py for the budgets.
"""

import pytest

from irlbench.core.registry import ALGORITHMS
from irlbench.suite import pins

PINNED = pins.load()
SPECS = pins.pinned_runs()
BY_ID = {pins.pin_id(s): s for s in PINNED["scores"]}


def test_every_registered_algorithm_is_pinned_on_every_seed_above_the_floor():
    assert {s["algo"] for s in PINNED["scores"]} == set(ALGORITHMS) - set(pins.UNPINNED)
    for algo in pins.UNPINNED:  # an unpinned method runs another method's losses (a registry variant)
        assert ALGORITHMS[algo].yaml_of in pins.BUDGETS, f"{algo} is unpinned and its losses are pinned nowhere"
    assert sorted(BY_ID) == sorted(pins.pin_id(s) for s in SPECS), "re-pin with `irlbench pin --update`"
    assert PINNED["tolerance_normalised"] == pins.TOLERANCE and PINNED["floor_normalised"] == pins.FLOOR
    low = {k: round(s["normalised"], 3) for k, s in BY_ID.items() if s["normalised"] < pins.FLOOR}
    assert not low, f"pins below the floor {pins.FLOOR}: {low}"
    for s in PINNED["scores"]:
        assert s["commit"] and s["versions"]["torch"], f"{pins.pin_id(s)} records no commit or versions"
        assert not s["commit"].endswith("-dirty"), f"{pins.pin_id(s)} was pinned from uncommitted code"


def test_the_tolerance_leaves_room_under_the_floor():
    # a pin at >= FLOOR that moves by the tolerance is still far above an unlearned score (<= 0.5)
    assert pins.TOLERANCE <= 0.1 and pins.FLOOR - pins.TOLERANCE > 0.5


def test_every_default_pin_holds_under_other_rounding():
    # pins that a rounding change re-rolls below the floor (a budget just as the method reaches the expert, or an
    # oscillating method) would fail on another CPU: spread.json re-runs each with SAC's autograd update
    assert pins.SPREAD_FILE.exists(), "no rounding spread measured: `irlbench pin --spread --workers 2`"
    spread = pins.load_spread()
    for spec in SPECS:
        if pins.spec_is_slow(spec) or not pins.rounding_sensitive(spec):
            continue
        entry = spread["pins"].get(pins.pin_id(spec))
        assert entry is not None and pins.spread_matches(entry, BY_ID[pins.pin_id(spec)]), (
            f"{pins.pin_id(spec)}: rounding spread not measured for its pin: `irlbench pin --spread --only {spec['algo']}`")
    for pin, entry in spread["pins"].items():
        if pin in BY_ID and pins.spread_matches(entry, BY_ID[pin]):
            assert entry["difference"] <= pins.TOLERANCE and entry["rerun"] >= pins.FLOOR - pins.TOLERANCE, (
                f"{pin}: pinned {entry['pinned']:.3f}, {entry['rerun']:.3f} under autograd rounding: a fragile budget")


@pytest.mark.parametrize("spec", [pytest.param(s, marks=[pytest.mark.slow] if pins.spec_is_slow(s) else [])
                                  for s in SPECS], ids=[pins.pin_id(s) for s in SPECS])
def test_pinned_score_reproduces(spec, results):
    pinned = BY_ID.get(pins.pin_id(spec))
    assert pinned is not None, f"{pins.pin_id(spec)} is not pinned: `irlbench pin --update --only {spec['algo']}`"
    assert {k: pinned[k] for k in spec} == spec, "the pinned set changed: re-pin with `irlbench pin --update` and say why"
    got = pins.run_pinned(spec, results)
    where = f"{pins.pin_id(spec)} on {spec['task']} after {spec['steps']} steps"
    assert got["normalised"] >= pins.FLOOR - PINNED["tolerance_normalised"], (
        f"{where}: normalised {got['normalised']:.4f}, below the floor {pins.FLOOR}: the method no longer learns")
    assert abs(got["normalised"] - pinned["normalised"]) <= PINNED["tolerance_normalised"], (
        f"{where}: normalised {got['normalised']:.4f}, pinned {pinned['normalised']:.4f} at {pinned['commit'][:10]}")


def _fake_runs(scores):
    """run_all stand-in: each spec scores scores[algo] (no training)."""
    def run_all(specs, workers=1, autograd=False, progress=True):
        return [{**s, "return_mean": 0.0, "normalised": scores[s["algo"]], "curve": [scores[s["algo"]]]} for s in specs]
    return run_all


def test_update_writes_only_learned_pins_and_keeps_the_others(tmp_path, monkeypatch):
    from irlbench.common.errors import UserError

    monkeypatch.setattr(pins, "PINS_FILE", tmp_path / "scores.json")
    monkeypatch.setattr(pins, "run_all", _fake_runs({a: 0.9 for a in ALGORITHMS}))
    pins.update(progress=False)
    assert len(pins.load()["scores"]) == len(SPECS)
    monkeypatch.setattr(pins, "run_all", _fake_runs({**{a: 0.9 for a in ALGORITHMS}, "gail": 0.3, "bc": 0.95}))
    with pytest.raises(UserError, match=r"below the floor 0\.8: gail-s0 0\.300; gail-s1 0\.300"):
        pins.update(progress=False, only=["gail", "bc"])
    written = {pins.pin_id(s): s["normalised"] for s in pins.load()["scores"]}
    # the failed re-pin leaves gail's earlier pins as they were (so the test keeps failing until it learns again)
    assert written["gail-s0"] == 0.9 and written["bc-s1"] == 0.95 and written["sac-s0"] == 0.9
    with pytest.raises(UserError, match="pin --only: unknown algorithm"):
        pins.update(progress=False, only=["gial"])


def test_every_demo_run_is_a_pinned_run():
    """`make demo` runs exactly pinned configurations (same algorithm, task, seed, budget, resolved settings),
    so each cell of its table is a score the pins hold at >= FLOOR on both seeds."""
    from irlbench.core.resolve import resolve_config
    from irlbench.suite.specs import expand, load_suite

    pinned = {(s["algo"], s["task"], s["seed"]): s for s in SPECS}
    for run in expand(load_suite("demo")):
        spec = pinned.get((run.algo, run.task, run.seed))
        assert spec is not None, f"demo run {run.algo} {run.task} seed {run.seed} is not a pin"
        demo_cfg = resolve_config(run.algo, run.task, run.seed, run.overrides, run.steps).to_dict()
        pin_cfg = resolve_config(spec["algo"], spec["task"], spec["seed"], spec["overrides"], spec["steps"]).to_dict()
        assert demo_cfg == pin_cfg, f"demo's {run.algo} differs from its pin"
        assert BY_ID[pins.pin_id(spec)]["normalised"] >= pins.FLOOR



def test_every_family_has_a_pin_on_a_discrete_task():
    """Issue 52: each family's discrete form (its own code path) is pinned on a Discrete task at a learning budget."""
    from irlbench.envs import get_task

    families = {"cloning": {"bc", "dagger"}, "rl": {"sac", "sqil"}, "adversarial": {"gail", "dac", "airl"},
                "soft-q": {"iq_learn", "p2il"}, "sample-based irl": {"ml_irl", "piro", "f_irl"},
                "rank game": {"rank_pal", "rank_ral"}, "moment matching": {"mm", "hype"}}
    discrete = [s for s in SPECS if s.get("discrete")]
    assert all(get_task(s["task"]).discrete for s in discrete)
    missing = [name for name, members in families.items() if not members & {s["algo"] for s in discrete}]
    assert not missing, f"no discrete pin for the {', '.join(missing)} family"

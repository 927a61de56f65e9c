"""The house rules that keep the code readable: documented public functions, an import graph without cycles,
declarative checkpoints, one seeding scheme."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

from irlbench.core import registry
from irlbench.run.build import build_algorithm

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"irlbench": ROOT / "irlbench", "irlbench.algorithms": ROOT / "algorithms", "irlbench.envs": ROOT / "envs"}


def modules() -> dict[str, Path]:
    """Every module of the package by its import name (algorithms/ and envs/ install as irlbench.*)."""
    out = {}
    for prefix, folder in PACKAGES.items():
        for path in folder.rglob("*.py"):
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([prefix, *parts])
            if prefix == "irlbench" and parts[:1] in (["algorithms"], ["envs"]):
                continue  # a worktree's links to algorithms/ and envs/
            out[name] = path
    return out


def all_imports(path: Path, name: str, known: set[str]) -> set[str]:
    """The package modules `path` imports, at module level or inside a function (a deferred import is still an
    edge of the graph: hiding a cycle behind it is what this test is for)."""
    found = set()
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in known and t != name}
    return found


def test_the_import_graph_has_no_cycles():
    mods = modules()
    graph = {name: all_imports(path, name, set(mods)) for name, path in mods.items()}
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt] if nxt in stack else [node, nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])


# Imports a function may defer, each for its reason; every other import sits at the top of its module.
DEFERRED = {
    "matplotlib": "figures only: ~0.5 s and a backend choice that a headless sweep never needs",
    "rliable": "aggregate statistics of the tables only (and its arch/pandas pins)",
    "pandas": "CSV tables of the benches and the arena's tracks only",
    "scipy": "the grid's rank correlations and the figures' bootstrap only",
    "stable_baselines3": "the PPO experts and the SB3 bench only",
    "mujoco": "MuJoCo tasks only: the grid, arena and box2d tasks run without the simulator",
    "minari": "the Minari file format only (an optional dataset standard)",
    "ray": "the Ray backend of a sweep only (an optional extra)",
    "tensorboard": "run.tensorboard=true only (an optional extra)",
    "torch.utils.tensorboard": "run.tensorboard=true only (it imports the optional tensorboard package)",
    "gymnasium_robotics": "AntMaze and Adroit only (it registers ~100 environments on import)",
    "unittest": "the bench's patch of SB3's logger only",
}
# modules whose function-level imports of the package are deliberate
DEFERRING_MODULES = {
    "irlbench.cli": "dispatch imports only the wing of the verb it runs, so `irlbench --help` starts at once",
    "irlbench.envs": "the env modules register themselves with gymnasium and import this package first",
    "irlbench.envs.expert_reset": "imported by irlbench.envs, whose set_sim_state it calls",
}


def function_level_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import inside a function of `path`."""
    found = []
    for fn in ast.walk(ast.parse(path.read_text())):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.Import):
                    found += [(node.lineno, a.name) for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    found.append((node.lineno, node.module))
    return sorted(set(found))


def _deferrable(module: str) -> bool:
    return any(module == name or module.startswith(name + ".") for name in DEFERRED)


def test_a_function_defers_only_a_heavy_optional_import():
    offenders = []
    for name, path in modules().items():
        for line, module in function_level_imports(path):
            if _deferrable(module) or (module.split(".")[0] == "irlbench" and name in DEFERRING_MODULES):
                continue
            offenders.append(f"{path.relative_to(ROOT)}:{line} imports {module} inside a function")
    assert not offenders, "move these imports to the top of their module (or name the reason in DEFERRED):\n" + \
        "\n".join(offenders)


def test_every_public_function_of_the_core_has_a_docstring():
    missing = []
    for path in sorted((ROOT / "irlbench").rglob("*.py")):
        if path.relative_to(ROOT / "irlbench").parts[0] in ("algorithms", "envs"):
            continue
        tree = ast.parse(path.read_text())
        for node in tree.body:
            members = [(node.name, node)] if isinstance(node, ast.FunctionDef) else []
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                members = [(f"{node.name}.{m.name}", m) for m in node.body if isinstance(m, ast.FunctionDef)]
            missing += [f"{path.relative_to(ROOT)}: {q}" for q, fn in members
                        if not fn.name.startswith("_") and ast.get_docstring(fn) is None]
    assert not missing, "public functions without a docstring:\n" + "\n".join(missing)


def test_no_algorithm_seeds_the_process_generators():
    """Network initialisation is seeded once by the trainer; samplers use named streams (irlbench.common.seeding)."""
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "algorithms").rglob("*.py")
                 if "torch.manual_seed" in p.read_text() or "np.random.seed" in p.read_text()
                 or "Generator().manual_seed" in p.read_text() or "default_rng(" in p.read_text()]
    assert not offenders, f"algorithms that seed generators themselves (use irlbench.common.seeding): {offenders}"


@pytest.mark.parametrize("algo", sorted(registry.ALGORITHMS))
def test_checkpoints_are_declarative_and_every_named_attribute_is_saved(algo, tmp_path):
    """Each registered method saves exactly its `checkpointed` names (no hand-written state dict pairs left
    but DAgger's env, which is not an attribute), and loading its own state works."""
    from irlbench.core.resolve import resolve_config

    cls = registry.load_algorithm_class(algo)
    assert cls.checkpointed_attributes(), f"{algo} checkpoints nothing"
    entry = registry.get_algorithm_entry(algo)
    task = "GridWorld-v0" if entry.tabular else ("InvertedPendulum-v4" if entry.needs_sim_state else "Pendulum-v1")
    over: dict = {"sac": {"hidden_sizes": [8, 8], "batch_size": 8, "buffer_size": 1000}} if not cls.offline else {}
    if algo == "csil":
        over.update(bc_steps=2, critic_pretrain_steps=2)
    if algo == "rank_pal" or algo == "rank_ral":
        over.update(ranking="vanilla")
    algorithm = build_algorithm(resolve_config(algo, task, 0, over)).algorithm
    state = algorithm.state_dict()
    assert set(cls.checkpointed_attributes()) <= set(state)
    algorithm.load_state_dict(state)
    from irlbench.common.errors import UserError

    with pytest.raises(UserError, match="lacks"):
        algorithm.load_state_dict({k: v for k, v in state.items() if k != cls.checkpointed_attributes()[-1]})
    from irlbench.suite.sweep import learns_reward

    if learns_reward(algo):  # what re-optimisation and transfer read: r(s, a, s') on a batch, finite, one per row
        import torch

        obs = torch.as_tensor(algorithm.ctx.eval_env.observation_space.sample()[None].repeat(4, 0), dtype=torch.float32)
        act = torch.as_tensor(algorithm.ctx.eval_env.action_space.sample()[None].repeat(4, 0), dtype=torch.float32)
        r = algorithm.reward(obs, act, obs)
        assert r.shape == (4,) and torch.isfinite(r).all(), f"{algo}.reward gave {r}"
    if cls.batch_act:  # the lock-step evaluator hands it a batch: each row's action as when asked alone
        import numpy as np

        rows = np.stack([algorithm.ctx.eval_env.observation_space.sample() for _ in range(5)])
        batched = algorithm.act(rows, True)
        assert batched.shape == (5, algorithm.ctx.eval_env.action_space.shape[0])
        np.testing.assert_allclose(batched, np.stack([algorithm.act(o, True) for o in rows]), rtol=0, atol=1e-5)


def test_the_readme_table_of_methods_is_the_registry_s():
    """The README's method table is generated (`irlbench list --markdown`): a new registry line shows up there."""
    readme = (ROOT / "README.md").read_text()
    start = readme.index("| name | what | file |")
    assert readme[start:readme.index("<!-- /methods -->")] == registry.methods_markdown(), (
        "README's method table is stale: paste `irlbench list --markdown` between its markers")
    for name, entry in registry.ALGORITHMS.items():
        assert (ROOT / registry.source_file(entry)).exists(), f"{name}: {registry.source_file(entry)} does not exist"


# The expert pipeline's work folders are not run folders: their checkpoint.pt is the expert training's own.
RUN_FILE_NAMES_ALLOWED_IN = {"irlbench.run.folder", "irlbench.experts.sac_expert", "irlbench.experts.training"}


def run_file_literals(path: Path, names: set[str]) -> list[tuple[int, str]]:
    """String literals (docstrings aside) that name a run-folder file: the name itself, a path ending in it, or
    a glob for it."""
    tree = ast.parse(path.read_text())
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and n.body
                  and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            text = node.value.strip()
            if any(text == n or text.endswith("/" + n) for n in names):
                found.append((node.lineno, text))
    return found


def test_no_module_but_run_folder_names_a_run_folder_file():
    from irlbench.run.folder import RunFolder

    names = {RunFolder.CONFIG, RunFolder.META, RunFolder.STATUS, RunFolder.EVALS, *RunFolder.LOGS,
             RunFolder.CHECKPOINT, RunFolder.BEST, RunFolder.REWARD_MAP, RunFolder.TRANSFER, RunFolder.TRAJECTORIES}
    offenders = [f"{path.relative_to(ROOT)}:{line} {text!r}" for name, path in modules().items()
                 if name not in RUN_FILE_NAMES_ALLOWED_IN for line, text in run_file_literals(path, names)]
    assert not offenders, "name run-folder files through irlbench.run.folder.RunFolder:\n" + "\n".join(offenders)
    planted = ROOT / "tests" / "test_house.py"  # this file names them (as data): the check sees such a literal
    assert run_file_literals(planted, {"evals.csv"})


def _tool(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_methods_page_is_generated_from_the_registry_docstrings_and_pins():
    """docs/methods.md's generated part is what tools/gen_docs.py makes today: a new method, a changed docstring
    or a new pin shows up there, and a hand edit between the markers fails here."""
    gen = _tool("gen_docs")
    page = gen.PAGE.read_text()
    assert gen.render(page) == page, "docs/methods.md is stale: run `python tools/gen_docs.py`"
    for name in registry.ALGORITHMS:
        assert f"### `{name}`" in page
    assert "### `not_a_method`" not in gen.render(page.replace("### `bc`", "### `not_a_method`"))


def _lint_tool():
    spec = importlib.util.spec_from_file_location("staged", ROOT / "tools" / "staged.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_wings_keep_their_layers_and_a_planted_upward_import_breaks_them(tmp_path):
    """.importlinter's layers hold today, and a deferred import of a higher wing (inside a function, where the old
    top-level check could not see it) in the bottom wing is reported by name."""
    tool = _lint_tool()
    kept = tool.check(tool.staged_package(tmp_path / "kept"), capture=True)
    assert kept.returncode == 0, kept.stdout + kept.stderr
    planted = tool.staged_package(tmp_path / "planted")
    errors = planted / "irlbench" / "common" / "errors.py"
    errors.write_text(errors.read_text() + "\n\ndef _planted():\n    from irlbench.report import tables  # noqa\n")
    broken = tool.check(planted, capture=True)
    assert broken.returncode != 0
    assert "irlbench.common.errors -> irlbench.report.tables" in broken.stdout

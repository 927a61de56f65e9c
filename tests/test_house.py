"""The house rules that keep the code readable: documented public functions, an import graph without cycles,
declarative checkpoints, one seeding scheme."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from irlbench import registry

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


def top_level_imports(path: Path, name: str, known: set[str]) -> set[str]:
    """The package modules `path` imports at module level (imports inside functions are deliberately lazy)."""
    found = set()
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    for node in ast.parse(path.read_text()).body:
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
    graph = {name: top_level_imports(path, name, set(mods)) for name, path in mods.items()}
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
    """Network initialisation is seeded once by the trainer; samplers use named streams (irlbench.seeding)."""
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "algorithms").rglob("*.py")
                 if "torch.manual_seed" in p.read_text() or "np.random.seed" in p.read_text()
                 or "Generator().manual_seed" in p.read_text() or "default_rng(" in p.read_text()]
    assert not offenders, f"algorithms that seed generators themselves (use irlbench.seeding): {offenders}"


@pytest.mark.parametrize("algo", sorted(registry.ALGORITHMS))
def test_checkpoints_are_declarative_and_every_named_attribute_is_saved(algo, tmp_path):
    """Each registered method saves exactly its `checkpointed` names (no hand-written state dict pairs left
    but DAgger's env, which is not an attribute), and loading its own state works."""
    from irlbench.resolve import resolve_config
    from irlbench.trainer import Trainer

    cls = registry.load_algorithm_class(algo)
    assert cls.checkpointed_attributes(), f"{algo} checkpoints nothing"
    entry = registry.get_algorithm_entry(algo)
    task = "GridWorld-v0" if entry.tabular else ("InvertedPendulum-v4" if entry.needs_sim_state else "Pendulum-v1")
    over: dict = {"sac": {"hidden_sizes": [8, 8], "batch_size": 8, "buffer_size": 1000}} if not cls.offline else {}
    if algo == "csil":
        over.update(bc_steps=2, critic_pretrain_steps=2)
    if algo == "rank_pal" or algo == "rank_ral":
        over.update(ranking="vanilla")
    algorithm = Trainer(resolve_config(algo, task, 0, over), tmp_path, progress=False)._build()
    state = algorithm.state_dict()
    assert set(cls.checkpointed_attributes()) <= set(state)
    algorithm.load_state_dict(state)
    from irlbench.errors import UserError

    with pytest.raises(UserError, match="lacks"):
        algorithm.load_state_dict({k: v for k, v in state.items() if k != cls.checkpointed_attributes()[-1]})
    from irlbench.sweep import learns_reward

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

"""DAgger: its beta schedules, and a smoke run."""



from irlbench.algorithms.dagger import DAggerConfig, beta
from irlbench.run.trainer import run_experiment


def test_dagger_beta_schedules():
    linear = DAggerConfig(beta_rounds=4)
    assert [beta(linear, i) for i in range(6)] == [1.0, 0.75, 0.5, 0.25, 0.0, 0.0]
    expo = DAggerConfig(beta_schedule="exponential", beta_decay=0.5)
    assert [beta(expo, i) for i in range(3)] == [1.0, 0.5, 0.25]


def test_dagger_smoke_run(results):
    over = {"round_steps": 100, "bc_updates": 20, "run": {"eval_every": 100, "eval_episodes": 1}}
    _, rows = run_experiment("dagger", "Pendulum-v1", 0, over, 200, "smoke", results, progress=False)
    assert len(rows) == 3

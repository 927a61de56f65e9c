import torch

from irlbench.sac.buffers import ReplayBuffer


def fill(buf, n, start=0):
    for i in range(start, start + n):
        buf.add([i, i], [i], float(i), [i + 1, i + 1], terminated=(i % 3 == 0))


def test_add_and_wraparound_keeps_latest():
    buf = ReplayBuffer(2, 1, capacity=5)
    fill(buf, 7)
    assert len(buf) == 5
    assert sorted(buf.obs[:, 0].tolist()) == [2, 3, 4, 5, 6]
    recent = buf.recent(3)
    assert recent["obs"][:, 0].tolist() == [4, 5, 6]
    assert recent["terminated"].tolist() == [0.0, 0.0, 1.0]


def test_sample_is_seeded_and_in_range():
    buf = ReplayBuffer(2, 1, capacity=100)
    fill(buf, 10)
    a = buf.sample(32, torch.Generator().manual_seed(1))
    b = buf.sample(32, torch.Generator().manual_seed(1))
    assert torch.equal(a["obs"], b["obs"])
    assert a["obs"][:, 0].max() <= 9 and (a["next_obs"] - a["obs"] == 1).all()


def test_state_dict_roundtrip_only_filled_part():
    buf = ReplayBuffer(2, 1, capacity=50)
    fill(buf, 8)
    state = buf.state_dict()
    assert state["obs"].shape[0] == 8
    other = ReplayBuffer(2, 1, capacity=50)
    other.load_state_dict(state)
    assert len(other) == 8 and other.pos == buf.pos
    assert torch.equal(other.obs[:8], buf.obs[:8])


def test_buffer_has_no_learned_reward_field():
    # rewards are relabelled at sample time; the buffer keeps only the env reward
    buf = ReplayBuffer(2, 1, capacity=4)
    fill(buf, 2)
    assert set(buf.sample(2, torch.Generator())) == {"obs", "act", "next_obs", "env_reward", "terminated"}

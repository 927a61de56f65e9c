"""irlbench/common/seeding.py: every random stream named and derived from the run seed."""

import numpy as np
import torch
from hypothesis import given
from hypothesis import strategies as st

from irlbench.common.seeding import (
    STREAMS,
    numpy_generator,
    preference_episode_seed,
    rollout_seed,
    seed_process,
    stream_seed,
    torch_generator,
)

seeds = st.integers(min_value=0, max_value=2**31)


@given(seeds)
def test_the_listed_streams_keep_their_historical_offsets(seed):
    # the pins were made with these offsets: changing one moves a method's numbers
    assert stream_seed(seed, "replay") == seed and stream_seed(seed, "discriminator") == seed + 3
    assert all(stream_seed(seed, p) == seed + o for p, o in STREAMS.items())


@given(seeds, st.text(min_size=1, max_size=20).filter(lambda p: p not in STREAMS))
def test_an_unlisted_purpose_gets_a_stable_offset_away_from_the_listed_ones(seed, purpose):
    offset = stream_seed(seed, purpose) - seed
    assert offset == stream_seed(seed + 1, purpose) - (seed + 1)  # the same offset at every seed
    assert offset >= 1000 > max(STREAMS.values())


def test_a_generator_replays_its_stream_and_two_purposes_draw_differently():
    a, b = torch_generator(7, "my_method_batches"), torch_generator(7, "my_method_batches")
    assert torch.equal(torch.rand(5, generator=a), torch.rand(5, generator=b))
    assert not torch.equal(torch.rand(5, generator=torch_generator(7, "my_method_batches")),
                           torch.rand(5, generator=torch_generator(7, "another_purpose")))
    assert numpy_generator(7, "x").random() == numpy_generator(7, "x").random()


@given(seeds, st.integers(min_value=0, max_value=10_000), st.integers(min_value=0, max_value=10_000))
def test_rollout_seeds_differ_between_iterations(seed, i, j):
    assert (rollout_seed(seed, i) == rollout_seed(seed, j)) == (i == j)


def test_preference_episodes_of_one_level_have_their_own_seeds():
    assert len({preference_episode_seed(3, level, ep) for level in range(5) for ep in range(100)}) == 500


def test_seeding_the_process_fixes_network_initialisation():
    seed_process(11)
    first = torch.nn.Linear(3, 2).weight.detach().clone(), np.random.rand()
    seed_process(11)
    assert torch.equal(torch.nn.Linear(3, 2).weight, first[0]) and np.random.rand() == first[1]

"""One seeding scheme: every random stream of a run is named here and derived from the run seed.

The trainer seeds torch's and numpy's process generators once with the run seed, before it builds the
algorithm, so network initialisation is a function of the seed (SAC's agent re-seeds at its own
construction, so an agent built anywhere else, by the expert pipeline or the bench, starts the same).
Everything that samples during training draws from its own generator, made here from (run seed, purpose):
a stream added for one purpose never shifts another's draws. The offsets are the ones each stream has
had since it was introduced, so pinned scores stay bit-identical; a purpose not listed (a new method's)
gets a stable offset from its name, so adding a method needs no entry here.
"""

from __future__ import annotations

import zlib

import numpy as np
import torch

# purpose: offset added to the run seed (values are historical; they only have to be distinct per method)
STREAMS: dict[str, int] = {
    "replay": 0,               # SAC's replay sampling (irlbench.sac.agent.SAC.generator)
    "bc_batches": 0,           # BC's and DAgger's minibatches
    "dagger_mixing": 0,        # DAgger's expert/learner coin flips (numpy)
    "tabular_actions": 0,      # sampled actions of tabular policies (numpy)
    "f_irl_discriminator": 1,  # f-IRL's density-ratio discriminator batches
    "discriminator": 3,        # the adversarial family's discriminator batches and penalty interpolates
    "expert_batches": 5,       # IQ-Learn's and P2IL's expert minibatches
    "rank_game": 11,           # rank-game's mixup rows
    "preference_noise": 5,     # rank-game pref: the noisy expert's action noise (numpy)
    "expert_resets": 17,       # FILTER's resets to expert states (numpy)
    "moment_cost": 23,         # the moment-matching family's cost-network batches
    "csil": 29,                # CSIL's expert minibatches
}


def stream_seed(seed: int, purpose: str) -> int:
    """The seed of one named stream of a run."""
    if purpose in STREAMS:
        return seed + STREAMS[purpose]
    return seed + 1000 + zlib.crc32(purpose.encode()) % 1_000_000  # away from the listed offsets


def torch_generator(seed: int, purpose: str) -> torch.Generator:
    """A torch generator for one purpose of a run (its own stream, seeded from the run seed)."""
    return torch.Generator().manual_seed(stream_seed(seed, purpose))


def numpy_generator(seed: int, purpose: str) -> np.random.Generator:
    """A numpy generator for one purpose of a run."""
    return np.random.default_rng(stream_seed(seed, purpose))


def rollout_seed(seed: int, iteration: int) -> int:
    """The env seed of the sample-based IRL family's agent rollouts in outer iteration `iteration`."""
    return seed * 1_000_003 + 7 * iteration


def preference_episode_seed(seed: int, level: int, episode: int) -> int:
    """The env seed of rank-game's offline ranking episode `episode` at noise level `level`."""
    return seed * 7919 + 100 * level + episode


def seed_process(seed: int) -> None:
    """Seed torch's and numpy's process generators (network initialisation): the trainer's one call."""
    torch.manual_seed(seed)
    np.random.seed(seed)

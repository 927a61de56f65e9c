"""GAIL (Ho & Ermon, NeurIPS 2016) on the shared adversarial core: D(s, a) by BCE, expert vs agent.

Policy reward `reward_type` (YAML): gail = -log(1 - D) (default; imitation's and the PIRO
authors' choice, so results are comparable with theirs; positive, so on terminating tasks it
favours long episodes: switch `absorbing: true` to remove that bias), log_d = log D
(negative: favours ending early), logit = log D - log(1 - D) (the sum of both).

The discriminator is the reference's reward net: imitation's BasicRewardNet on (s, a), a 32x32 ReLU MLP behind a
RunningNorm of its inputs, whose statistics learn from the discriminator's training batches only (the PIRO
authors' harness builds it with normalize_input_layer=RunningNorm), trained by Adam at torch's default lr 1e-3
(imitation passes the discriminator's Adam no lr). Until issue 49 it was a 256x256 tanh MLP on raw inputs at lr
3e-4, which does not hold InvertedPendulum-v4: `irlbench run --algo gail --env InvertedPendulum-v4`, seeds
0/1/2, finals 0.08 / 0.16 / 0.13 at the task's 20k (seed 0: 0.92 at 16k, 1.00 at 18k, 0.08 at 20k), its
discriminator 0.65-0.86 accurate on the 10 demos while the policy still fell. With the reference's net and lr:
1.00 / 1.00 / 1.00 at 20k and at 40k (one evaluation at 26k dips on seeds 0 and 2: 0.29, 0.36); its accuracy
stays near 0.5 until the policy balances. Issue 49's note has the curves.

Deviations from the reference (imitation's gail.py): SAC instead of PPO as the policy optimiser (the
shared backend), with its discriminator schedule (disc_every / disc_steps / agent_window, on the replay buffer's
recent rows, where imitation trains on each PPO rollout).

On a Discrete task the discriminator reads (s, one-hot a) and the policy step is the backend's discrete SAC
(imitation's GAIL on a Discrete space one-hot encodes the action the same way, its preprocess_obs).

Reference budget: imitation's GAIL on PPO; the PIRO authors' harness (PolynomialTime/PIRO
baselines/GAIL/configs/gail_*.yml) ran 2.1M env steps on Hopper and 4.2M on the other MuJoCo tasks. irlbench runs
every method at the task's budget (1M on MuJoCo), so the paper's GAIL rows are at 2-4x ours.
"""

from dataclasses import dataclass

from irlbench.algorithms.adversarial.core import AdversarialConfig, AdversarialImitation


@dataclass(frozen=True)
class GAILConfig(AdversarialConfig):
    disc_hidden_sizes: tuple[int, ...] = (32, 32)  # imitation's BasicRewardNet
    disc_activation: str = "relu"
    disc_input_norm: bool = True                   # its normalize_input_layer=RunningNorm
    disc_lr: float = 1e-3                          # torch Adam's default: imitation sets none


class GAIL(AdversarialImitation):
    name = "gail"
    Config = GAILConfig
    supports_lfo = True  # lfo=true: the discriminator sees (s, s') pairs
    supports_discrete = True  # D(s, one-hot a) with the discrete SAC as the policy step

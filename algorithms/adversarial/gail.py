"""GAIL (Ho & Ermon, NeurIPS 2016) on the shared adversarial core: D(s, a) by BCE, expert vs agent.

Policy reward `reward_type` (YAML): gail = -log(1 - D) (default; imitation's and the PIRO
authors' choice, so results are comparable with theirs; positive, so on terminating tasks it
favours long episodes: switch `absorbing: true` to remove that bias), log_d = log D
(negative: favours ending early), logit = log D - log(1 - D) (the sum of both).

Deviations from the reference (imitation's gail.py): SAC instead of PPO as the policy optimiser (the
shared backend); the discriminator is a 256x256 tanh MLP without imitation's RunningNorm input
normalisation (imitation: BasicRewardNet 32x32 with RunningNorm).

Reference budget: imitation's GAIL on PPO; the PIRO authors' harness (PolynomialTime/PIRO
baselines/GAIL/configs/gail_*.yml) ran 2.1M env steps on Hopper and 4.2M on the other MuJoCo tasks. irlbench runs
every method at the task's budget (1M on MuJoCo), so the paper's GAIL rows are at 2-4x ours.
"""

from irlbench.algorithms.adversarial.core import AdversarialImitation


class GAIL(AdversarialImitation):
    name = "gail"

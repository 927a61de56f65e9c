"""DAC: Discriminator-Actor-Critic (Kostrikov et al., ICLR 2019) on the shared adversarial core.

Off-policy discriminator on the whole replay buffer, updated every env step, gradient penalty
(weight 10) on expert/agent interpolates, absorbing states for early terminations, policy reward
= the discriminator logit (DAC's default 'airl' reward). Expert transitions are not subsampled
(the reference subsamples every 20th; its absorbing-state weight 1/rate is then 1 here).
"""

from irlbench.adversarial import AdversarialIRL


class DAC(AdversarialIRL):
    name = "dac"

"""MM: moment-matching IRL (Swamy et al. 2021/2023), the plain form of irlbench.moment."""

from irlbench.moment import MomentMatching


class MM(MomentMatching):
    name = "mm"

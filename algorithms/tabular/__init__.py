"""The tabular family: reward learners on an exactly known MDP (the grid world), their base in core.py."""

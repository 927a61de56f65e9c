"""The bottom wing: errors, config files and their limits, seeding, atomic files, phase timing. Imports nothing
else of irlbench."""

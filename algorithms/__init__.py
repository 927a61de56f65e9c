"""One file per algorithm, with its YAML beside it. Installed as `irlbench.algorithms`."""

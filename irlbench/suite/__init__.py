"""Many runs: suites and their sweep (local processes or Ray), the pins, the benches, reward transfer."""

# The `make demo` suite: every algorithm that runs from committed cheap-task demos, small budgets.
description: "Demo: cheap tasks from committed expert demos"
algos: [bc]
tasks: [Pendulum-v1, InvertedPendulum-v4]
seeds: [0, 1]
steps: {bc: 5000}

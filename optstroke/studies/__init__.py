"""Studies built on the optimisers: evaluation, solve, phase sweeps, validation, reproductions."""

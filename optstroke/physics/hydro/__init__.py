"""Hydrodynamic models: one module per model, their registry, the environment beside them, the conformance check."""

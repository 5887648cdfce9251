"""The swimmer of spheres on a line: geometry, the triplet theory, the line's finite-amplitude models."""

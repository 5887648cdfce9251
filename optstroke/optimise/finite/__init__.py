"""Finite-amplitude formulations: the models' quadrature optimised for the line and the tree."""

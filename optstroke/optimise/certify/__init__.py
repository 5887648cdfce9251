"""Certified global upper bounds: the RLT relaxation, verified LP bounds and the branch-and-bound."""

"""The physics: the swimmer, its strokes, the leading-order theory and the finite-amplitude models."""

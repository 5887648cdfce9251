"""Leading-order formulations: Fourier NLP, sequential LP, interior point, phase-only, least power, eigen, convex."""

"""Tree swimmers in 3D: spheres and massless hubs joined by arms of fixed body-frame directions.

Physics notes, "Swimmers beyond the line": geometry (:mod:`.geometry`), mobilities (:mod:`.mobility`),
free-swimming twist (:mod:`.balance`), connection and curvature (:mod:`.curvature`), SE(3) motion (:mod:`.motion`).
"""

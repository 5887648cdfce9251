"""One BLAS thread per process, set before numpy or CasADi load their OpenBLAS.

CasADi's bundled OpenBLAS otherwise runs a second, spinning thread: the same wall time at
twice the CPU, and 2-3x slowdowns under load (solver notes, "Where optstroke's solve time
went"). Parallel multistart uses processes instead. A value the user set is kept.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

"""The stroke as a table: ``stroke.csv`` of a solve (tau, arm oscillations and their rates over one period)."""

from __future__ import annotations

import csv
import io

import numpy as np

from optstroke.physics.stroke import FourierStroke, sample_times


def stroke_csv(stroke: FourierStroke, points: int = 720) -> str:
    """CSV text: tau, lt_alpha, d lt_alpha/d tau on ``points`` times of one period."""
    tau = sample_times(points)
    lt, dlt = stroke.evaluate(tau)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    na = stroke.n_arms
    writer.writerow(["tau"] + [f"lt_{a + 1}" for a in range(na)] + [f"dlt_{a + 1}" for a in range(na)])
    for row in np.column_stack([tau, lt.T, dlt.T]):
        writer.writerow([f"{x:.12g}" for x in row])
    return buf.getvalue()

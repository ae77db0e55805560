"""The CSV tables a run writes (``flux.csv``, ``profile.csv``, ``shape.csv``,
``invasion.csv``, ``diagnostics.csv``, ...) as numpy arrays."""

import pathlib
from typing import Dict, Union

import numpy as np


def table(path: Union[str, "pathlib.Path"]) -> Dict[str, np.ndarray]:
    """Reads a run's CSV table: a header of column names, then rows of numbers. Returns one
    float64 array per column, in the header's order (an empty table gives empty arrays).
    ``path`` is the file, or a run folder and the file's name joined by the caller."""
    p = pathlib.Path(path)
    with p.open() as f:
        header = f.readline().strip()
        if not header:
            raise ValueError(f"{p}: no header line")
        names = header.split(",")
        rows = [line.strip().split(",") for line in f if line.strip()]
    for i, r in enumerate(rows):
        if len(r) != len(names):
            raise ValueError(
                f"{p}: row {i + 1} has {len(r)} values for {len(names)} columns"
            )
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(names))
    return {n: data[:, k].copy() for k, n in enumerate(names)}

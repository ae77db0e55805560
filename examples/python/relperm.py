"""Relative permeabilities of two fluids in layers from `relperm-slit` runs.

Each run folder's `flux.csv` holds the flux per width of the invader (the upper layer) and of
the resident (the lower one). Each is averaged over the last quarter of the run and divided
by the single-phase flux of the same fracture (a `permeability-slit` run's folder), giving
kr of both at the lower fluid's saturation S (its share of the fluid particles). Writes the
table as CSV and draws it beside the X-curves and the parallel plates' two-layer curves;
with `--reference`, the saved output of `meniscus fracture ... --below Z ...` (one Z per run,
in the same order), the local cubic law's layered shares too.

    python examples/python/relperm.py --single out/kr/single out/kr/z275 out/kr/z400 \
        --reference lcl.txt --csv kr.csv --out kr.png

Needs numpy and matplotlib.
"""

import argparse
import csv
import re
import sys

import numpy as np


def mean_fluxes(folder):
    """(S of the lower fluid, mean flux of the upper, mean flux of the lower)."""
    with open(f"{folder}/flux.csv") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{folder}/flux.csv has no rows")
    t_end = float(rows[-1]["time"])
    late = [r for r in rows if float(r["time"]) >= 0.75 * t_end]
    upper = np.mean([float(r["flux_per_width"]) for r in late])
    lower = (
        np.mean([float(r["resident_flux_per_width"]) for r in late])
        if "resident_flux_per_width" in late[0]
        else 0.0
    )
    n_up = int(late[-1]["fluid"])
    n_low = int(late[-1].get("resident") or 0)
    return n_low / (n_up + n_low), upper, lower


def reference(path):
    """The layered shares `meniscus fracture --below` printed, in order."""
    pattern = re.compile(r"layers split at z = ([-0-9.eE]+): the local cubic law carries ([0-9.]+)")
    with open(path) as f:
        return [(float(m.group(1)), float(m.group(2))) for m in map(pattern.search, f) if m]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="relperm-slit run folders")
    ap.add_argument("--single", required=True, help="the permeability-slit folder of the same fracture")
    ap.add_argument("--reference", help="saved output of meniscus fracture --below Z ...")
    ap.add_argument("--csv", default="kr.csv")
    ap.add_argument("--out", default="kr.png")
    a = ap.parse_args()

    _, q_single, _ = mean_fluxes(a.single)
    rows = []
    for run in a.runs:
        s, up, low = mean_fluxes(run)
        rows.append((run, s, low / q_single, up / q_single))
    ref = reference(a.reference) if a.reference else []
    if ref and len(ref) != len(rows):
        sys.exit(f"{a.reference} has {len(ref)} layered shares for {len(rows)} runs")

    with open(a.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "saturation_lower", "kr_lower", "kr_upper", "sum", "reference_lower", "reference_upper"])
        for k, (run, s, kl, ku) in enumerate(rows):
            r = ref[k][1] if ref else float("nan")
            w.writerow([run, f"{s:.4f}", f"{kl:.4f}", f"{ku:.4f}", f"{kl + ku:.4f}", f"{r:.4f}", f"{1 - r:.4f}"])
    print(f"wrote {a.csv}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    s = np.linspace(0, 1, 101)
    ax.plot(s, s, color="0.6", lw=1, ls=":", label="X-curves")
    ax.plot(s, 1 - s, color="0.6", lw=1, ls=":")
    ax.plot(s, 3 * s**2 - 2 * s**3, color="0.3", lw=1, ls="--", label="plates, two layers")
    ax.plot(s, 1 - (3 * s**2 - 2 * s**3), color="0.3", lw=1, ls="--")
    sat = np.array([r[1] for r in rows])
    ax.plot(sat, [r[2] for r in rows], "o", color="tab:blue", label="SPH, lower fluid")
    ax.plot(sat, [r[3] for r in rows], "s", color="tab:red", label="SPH, upper fluid")
    if ref:
        ax.plot(sat, [r[1] for r in ref], "x", color="tab:blue", ms=9, label="local cubic law, layered")
        ax.plot(sat, [1 - r[1] for r in ref], "x", color="tab:red", ms=9)
    ax.set_xlabel("saturation of the lower fluid S")
    ax.set_ylabel("relative permeability kr")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8, loc="center left")
    fig.tight_layout()
    fig.savefig(a.out, dpi=130)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()

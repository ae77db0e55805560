"""A fracture's capillary pressure-saturation curve with its van Genuchten and Brooks-Corey fits.

Run the built-in and fit it first (about ten minutes on two threads):

    meniscus run pc-rough --out out/pc-rough
    meniscus retention out/pc-rough

then

    python examples/python/retention.py out/pc-rough --out retention.png

retention.csv holds one point per slice of the fracture at the end of each stage (its
saturation, and its capillary pressure: the hydrostatic head of the liquid at rest, read
from the liquid's own pressure), retention_fit.csv the fits of each branch (drainage 0:
imbibition, 1: drainage), as docs/CURVES.md describes. Needs numpy and matplotlib, not the
meniscus package.
"""

import argparse
import pathlib

import numpy as np


def table(path):
    with open(path) as f:
        names = f.readline().strip().split(",")
        rows = [line.strip().split(",") for line in f if line.strip()]
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(names))
    return {n: data[:, k] for k, n in enumerate(names)}


def van_genuchten(pc, alpha, n, sr):
    return sr + (1.0 - sr) * (1.0 + (alpha * pc) ** n) ** (-(1.0 - 1.0 / n))


def brooks_corey(pc, entry, lam, sr):
    se = np.where(pc > entry, (np.maximum(pc, entry) / entry) ** (-lam), 1.0)
    return sr + (1.0 - sr) * se


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="a pc-rough (or pc-slit) run folder after `meniscus retention`")
    p.add_argument("--out", default="retention.png")
    a = p.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = pathlib.Path(a.run)
    pts = table(run / "retention.csv")
    fits = table(run / "retention_fit.csv")
    fig, ax = plt.subplots(figsize=(6.0, 4.5))
    colours = {0: "tab:blue", 1: "tab:red"}
    names = {0: "imbibition", 1: "drainage"}
    pc = np.linspace(1e-3, max(pts["capillary_pressure"].max(), 0.1) * 1.05, 400)
    for b in (0, 1):
        sel = (pts["drainage"] == b) & (pts["settled"] == 1)
        if sel.any():
            ax.plot(
                pts["saturation"][sel],
                pts["capillary_pressure"][sel],
                "o",
                ms=3.5,
                color=colours[b],
                label=f"{names[b]}: slices at rest",
            )
        row = np.nonzero(fits["drainage"] == b)[0]
        if len(row) == 0:
            continue
        k = row[0]
        if np.isfinite(fits["vg_alpha"][k]):
            s = van_genuchten(pc, fits["vg_alpha"][k], fits["vg_n"][k], fits["vg_sr"][k])
            ax.plot(s, pc, "-", color=colours[b], lw=1.2, label=f"{names[b]}: van Genuchten")
        if np.isfinite(fits["bc_entry"][k]):
            s = brooks_corey(pc, fits["bc_entry"][k], fits["bc_lambda"][k], fits["bc_sr"][k])
            ax.plot(s, pc, "--", color=colours[b], lw=1.0, label=f"{names[b]}: Brooks-Corey")
    ax.set_xlabel("wetting saturation S")
    ax.set_ylabel("capillary pressure Pc")
    ax.set_xlim(-0.02, 1.1)
    ax.set_ylim(0.0, pc[-1])
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"Pc(S): {run.name}", fontsize=9)
    fig.tight_layout()
    fig.savefig(a.out, dpi=130)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()

"""Relative permeabilities of two fluids in layers, drawn from `relperm-slit` runs.

`meniscus.relperm` (as `meniscus relperm SINGLE RUN...`) divides each run's fluxes by the
single-phase flux of the same fracture (a `permeability-slit` run's folder) and computes the
local cubic law's layered share on the run's own fracture. This draws the points beside the
X-curves, the parallel plates' two-layer curves and that reference, and prints the Corey fits.

    python examples/python/relperm.py --single out/kr/single out/kr/z275 out/kr/z400 \
        --out kr.png

Needs the meniscus package, numpy and matplotlib.
"""

import argparse

import numpy as np

import meniscus


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="relperm-slit run folders")
    ap.add_argument("--single", required=True, help="the permeability-slit folder of the same fracture")
    ap.add_argument("--out", default="kr.png")
    a = ap.parse_args()

    r = meniscus.relperm(a.single, a.runs)
    p = r["points"]
    for name in ("corey_resident", "corey_invader"):
        f = r[name]
        if f is not None:
            print(f"{name}: n {f['n']:.3f} +- {f['n_err']:.3f} (rms {f['rms']:.4f})")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    s = np.linspace(0, 1, 101)
    ax.plot(s, s, color="0.6", lw=1, ls=":", label="X-curves")
    ax.plot(s, 1 - s, color="0.6", lw=1, ls=":")
    ax.plot(s, 3 * s**2 - 2 * s**3, color="0.3", lw=1, ls="--", label="plates, two layers")
    ax.plot(s, 1 - (3 * s**2 - 2 * s**3), color="0.3", lw=1, ls="--")
    sat = p["saturation"]
    ax.plot(sat, p["kr_resident"], "o", color="tab:blue", label="SPH, lower fluid")
    ax.plot(sat, p["kr_invader"], "s", color="tab:red", label="SPH, upper fluid")
    ax.plot(sat, p["reference"], "x", color="tab:blue", ms=9, label="local cubic law, layered")
    ax.plot(sat, 1 - p["reference"], "x", color="tab:red", ms=9)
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

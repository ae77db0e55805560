"""The oscillation of a released drop from its shape.csv, against Lamb's mode-2 period.

Run the built-ins first (about 45 minutes each on one thread):

    meniscus run drop --out out/drop
    meniscus run drop-prolate --out out/drop-prolate

then

    python examples/python/drop_shape.py out/drop out/drop-prolate --out drop_shape.png

It reads each run's shape.csv (the condensed fluid's gyration tensor, written every
`[output] shape_every` steps), takes the deformation G_zz - (G_xx + G_yy)/2 after the walls
are removed (t >= --release, 120 in the built-ins), and prints its extrema, its zero
crossings about the mean and the period they give, beside Lamb's inviscid period
T = 2 pi sqrt(rho R^3 / (8 sigma)) for the drop's radius (from its gyration at t = 0,
<r^2> = 3 R^2 / 5) and density, with sigma the drop set's Kirkwood-Buff surface tension
(docs/VALIDATION.md). It needs numpy and matplotlib, not the meniscus package.
"""

import argparse
import math
import pathlib

import numpy as np


def read(folder):
    d = np.genfromtxt(pathlib.Path(folder) / "shape.csv", delimiter=",", names=True)
    return d


def crossings(t, x):
    out = []
    for i in range(len(x) - 1):
        if (x[i] < 0) != (x[i + 1] < 0):
            out.append(t[i] + (t[i + 1] - t[i]) * x[i] / (x[i] - x[i + 1]))
    return out


def extrema(t, s, floor):
    out = []
    for i in range(1, len(s) - 1):
        if (s[i] - s[i - 1]) * (s[i + 1] - s[i]) < 0 and abs(s[i]) > floor:
            out.append((t[i], s[i]))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="run folders holding shape.csv")
    p.add_argument("--release", type=float, default=120.0, help="time the walls go")
    p.add_argument("--sigma", type=float, default=1.2572, help="surface tension (drop set, 3D)")
    p.add_argument("--out", default="drop_shape.png")
    a = p.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for run in a.runs:
        d = read(run)
        g0 = d["gxx"][0] + d["gyy"][0] + d["gzz"][0]
        radius = math.sqrt(5.0 * g0 / 3.0)
        rho = d["count"][0] / (4.0 / 3.0 * math.pi * radius**3)
        lamb = 2.0 * math.pi * math.sqrt(rho * radius**3 / (8.0 * a.sigma))
        m = d["time"] >= a.release
        t, s = d["time"][m], d["deformation_z"][m]
        x = s - s.mean()
        cr = crossings(t, x)
        ex = extrema(t, s, 0.005)
        name = pathlib.Path(run).name
        print(f"{name}: R = {radius:.3f}, density {rho:.2f}, Lamb's period {lamb:.1f}")
        print("  extrema (t, deformation):", ", ".join(f"({u:.1f}, {v:+.3f})" for u, v in ex))
        print("  crossings of the mean:", ", ".join(f"{c:.1f}" for c in cr))
        if len(cr) >= 2:
            n = len(cr) - 1
            print(f"  period from {n} half periods: {2.0 * (cr[-1] - cr[0]) / n:.1f}")
        gaps = [ex[i + 1][0] - ex[i][0] for i in range(len(ex) - 1)]
        print("  half periods between extrema:", ", ".join(f"{g:.1f}" for g in gaps))
        ax.plot(d["time"], d["deformation_z"], label=f"{name} (Lamb T = {lamb:.0f})")
    ax.axvline(a.release, color="grey", lw=0.8, ls="--")
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("time")
    ax.set_ylabel("G_zz - (G_xx + G_yy)/2")
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("wrote", a.out)


if __name__ == "__main__":
    main()

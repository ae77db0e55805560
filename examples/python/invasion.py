"""The reduced-scale fracture invasion, and its saturation and front curvature against time.

Runs the built-in `fracture-nonwetting-reduced` (a non-wetting fluid entering a 12 x 3 x 6
slab between parallel plates under gravity along +x) through the run driver, exactly as
`meniscus run fracture-nonwetting-reduced` does, then reads the run's `invasion.csv` with
pandas (or numpy without it) and plots the saturation and the front's curvature against
time into a PNG.

    python examples/python/invasion.py [--out out/invasion-python] [--steps 1200] [--g 0.01]

About 10 s on 2 cores at the default 1200 steps (after the fill is relaxed).
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import meniscus  # noqa: E402


def read_csv(path):
    """The columns of a CSV file by name: with pandas if it is installed, else numpy."""
    try:
        import pandas as pd
    except ImportError:
        data = np.genfromtxt(path, delimiter=",", names=True)
        return {name: data[name] for name in data.dtype.names}
    frame = pd.read_csv(path)
    return {name: frame[name].to_numpy() for name in frame.columns}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/invasion-python", help="the run's folder")
    ap.add_argument("--steps", type=int, default=1200, help="steps of the invasion")
    ap.add_argument("--g", type=float, default=0.01, help="gravity along +x")
    ap.add_argument("--threads", type=int, default=0, help="threads (0: all cores)")
    args = ap.parse_args()

    s = meniscus.Scenario.builtin("fracture-nonwetting-reduced")
    # The built-in lists its phases: the invasion's steps are the invade phase's.
    s.set("phases.invade.steps", args.steps).set("invasion.g", args.g)
    # Pictures and snapshots at a third, two thirds and the end, as `meniscus invade --steps`
    # moves them.
    n = args.steps
    pictures = sorted({n // 3, 2 * n // 3, n})
    s.set("phases.invade.observers.pictures.steps", pictures)
    s.set("phases.invade.observers.snapshots.steps", pictures)
    report = meniscus.run(s, out=args.out, threads=args.threads, force=True)
    print(report["summary"])

    out = pathlib.Path(report["out_dir"])
    rows = read_csv(out / "invasion.csv")
    t, saturation, curvature = rows["time"], rows["saturation"], rows["curvature"]

    fig, (a, b) = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True)
    a.plot(t, saturation, color="tab:blue")
    a.set_ylabel("saturation")
    a.set_title(f"non-wetting invasion, g = {args.g}")
    b.plot(t, curvature, color="tab:red")
    b.axhline(0.0, color="0.6", lw=0.8)
    b.set_ylabel("front curvature (> 0: convex)")
    b.set_xlabel("time")
    fig.tight_layout()
    png = out / "saturation_curvature.png"
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()

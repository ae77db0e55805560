"""Contact angle against the wetting strength, in 2D.

Sweeps the fluid-wall strength ratio s_fb/s_ff over a few values; for each, a disc of
liquid (R = 2) settles on a wall of boundary particles and its surface is fitted by a
circle (the contact-angle study of `meniscus validate contact-angle`, one drop at a time).
Plots the angle against the ratio into a PNG.

    python examples/python/contact_angle_sweep.py [--out contact_angle_sweep.png] [--quick]

About 10 s per drop on 2 cores (the quick sweep has three).
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import meniscus  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="contact_angle_sweep.png", help="the PNG to write")
    ap.add_argument("--quick", action="store_true", help="three ratios instead of six")
    ap.add_argument("--threads", type=int, default=0, help="threads (0: all cores)")
    args = ap.parse_args()

    ratios = [0.1, 0.5, 2.0] if args.quick else [0.1, 0.25, 0.5, 0.75, 1.0, 2.0]
    rows = []
    for ratio in ratios:
        r = meniscus.contact_angle(ratio, dim=2, threads=args.threads)
        # A drop that spread over the wall has no cap to fit: its angle is 0.
        angle = 0.0 if r["spread"] else r["angle_deg"]
        rows.append((ratio, angle, r["spread"]))
        print(f"s_fb/s_ff = {ratio:<5} angle {angle:6.1f} deg{' (spread)' if r['spread'] else ''}")

    ratio, angle, spread = (np.array(c) for c in zip(*rows))
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot(ratio, angle, "o-", color="tab:blue", label="measured (circle fit)")
    ax.plot(ratio[spread], angle[spread], "s", color="tab:red", label="spread over the wall")
    ax.axhline(90.0, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("s_fb / s_ff")
    ax.set_ylabel("contact angle θ (degrees)")
    ax.set_ylim(-5, 185)
    ax.set_title("2D sessile drop, R = 2")
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

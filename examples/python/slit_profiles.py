"""Velocity profiles between parallel plates against plane Poiseuille flow, one and two layers.

Run the built-ins first (about two minutes each on one thread):

    meniscus run permeability-slit --out out/permeability-slit
    meniscus run relperm-slit --out out/relperm-slit

then

    python examples/python/slit_profiles.py out/permeability-slit out/relperm-slit --out slit_profiles.png

Each run's profile.csv holds the mean v_x in slabs across the gap at the run's last step. The
analytic profiles are those of docs/CURVES.md: the cubic law's parabola for one fluid, and
two-layer Poiseuille flow (velocity and shear stress continuous at the interface) for the
resident of viscosity ETA_LOW below z = BELOW and the invader of viscosity 1 above. The plates'
surfaces lie at LOW and LOW + A (1.5 and 4.5 in the built-ins); rho g = 38 x 0.001. Needs numpy
and matplotlib, not the meniscus package.
"""

import argparse

import numpy as np


def two_layer(z, a, d, eta_low, eta_high, rho_g):
    c = rho_g * (d * d / eta_low - (d * d - a * a) / eta_high) / (
        2.0 * (d / eta_low - (d - a) / eta_high)
    )
    low = (c * z - rho_g * z * z / 2.0) / eta_low
    high = (c * (z - a) - rho_g * (z * z - a * a) / 2.0) / eta_high
    u = np.where(z < d, low, high)
    return np.where((z < 0) | (z > a), 0.0, u)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("single", help="a permeability-slit run folder")
    p.add_argument("layers", help="a relperm-slit run folder")
    p.add_argument("--low", type=float, default=1.5)
    p.add_argument("--gap", type=float, default=3.0)
    p.add_argument("--below", type=float, default=3.0)
    p.add_argument("--eta-low", type=float, default=4.0)
    p.add_argument("--rho-g", type=float, default=0.038)
    p.add_argument("--out", default="slit_profiles.png")
    a = p.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharey=True)
    z = np.linspace(a.low - 0.2, a.low + a.gap + 0.2, 400)
    for ax, folder, title, theory in [
        (axes[0], a.single, "one fluid (eta 1)", two_layer(z - a.low, a.gap, a.gap, 1.0, 1.0, a.rho_g)),
        (
            axes[1],
            a.layers,
            f"two layers (eta {a.eta_low:g} below z = {a.below:g}, 1 above)",
            two_layer(z - a.low, a.gap, a.below - a.low, a.eta_low, 1.0, a.rho_g),
        ),
    ]:
        d = np.genfromtxt(f"{folder}/profile.csv", delimiter=",", names=True)
        last = d["step"] == d["step"].max()
        ax.plot(d["mean_vx"][last], d["z"][last], "o", ms=3, label="SPH, slabs 0.1 thick")
        ax.plot(theory, z, "-", label="Poiseuille, no-slip plates")
        for w in (a.low, a.low + a.gap):
            ax.axhline(w, color="grey", lw=0.8)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("v_x")
    axes[0].set_ylabel("z")
    axes[0].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("wrote", a.out)


if __name__ == "__main__":
    main()

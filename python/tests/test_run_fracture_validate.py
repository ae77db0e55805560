"""run(), fractures and the validation studies."""

import numpy as np
import pytest

import meniscus
from conftest import ROOT


def test_run_writes_a_run_folder_and_resumes(small, tmp_path):
    out = tmp_path / "run"
    small.set("time.steps", 8).set("output.checkpoint_every", 4)
    r = meniscus.run(small, out=out, threads=1, stop_at=(1, 4))
    assert r["interrupted"] and r["steps"] == 4
    assert (out / "checkpoint.bin").is_file() and (out / "diagnostics.csv").is_file()
    r = meniscus.run(resume=out / "checkpoint.bin", threads=1)
    assert not r["interrupted"] and r["steps"] == 8
    # The whole run in one go agrees with the stopped and resumed one.
    whole = meniscus.run(small, out=tmp_path / "whole", threads=1)
    a = meniscus.Simulation.load(whole["checkpoint"])
    b = meniscus.Simulation.load(r["checkpoint"])
    assert np.array_equal(a.positions.view(np.uint64), b.positions.view(np.uint64))


def test_run_refuses_a_folder_of_another_run(small, tmp_path):
    meniscus.run(small, out=tmp_path / "x", threads=1)
    other = meniscus.Scenario.builtin("drop-2d").set("time.end_time", 0.04)
    with pytest.raises(meniscus.RunError, match="output folder"):
        meniscus.run(other, out=tmp_path / "x", threads=1)


def test_run_accepts_a_builtin_name_and_names_bad_progress(tmp_path):
    with pytest.raises(meniscus.InputError, match="progress"):
        meniscus.run("drop-2d", out=tmp_path / "p", progress="fancy")


def test_fracture_arrays():
    f = meniscus.fracture(hurst=0.7, size=(16.0, 8.0), aperture=(0.5, 3.0), seed=3)
    a, lo, up = f.aperture, f.lower, f.upper
    assert a.shape == lo.shape == up.shape == (32, 64)
    assert f.x.shape == (64,) and f.y.shape == (32,)
    assert np.array_equal(a, np.maximum(up - lo, 0.0))
    s = f.stats()
    assert abs(s["min"] - 0.5) < 1e-9 and abs(s["max"] - 3.0) < 1e-9
    assert abs(s["mean"] - a.mean()) < 1e-9
    # Seeded: the same seed, the same walls; another seed, others.
    g = meniscus.fracture(hurst=0.7, size=(16.0, 8.0), aperture=(0.5, 3.0), seed=3)
    assert np.array_equal(g.lower, lo)
    h = meniscus.fracture(hurst=0.7, size=(16.0, 8.0), aperture=(0.5, 3.0), seed=4)
    assert not np.array_equal(h.lower, lo)


def test_fracture_ranges_are_named():
    with pytest.raises(meniscus.InputError, match="Hurst"):
        meniscus.fracture(hurst=1.5)
    with pytest.raises(meniscus.InputError, match="lx"):
        meniscus.fracture(size=(-1.0, 8.0))


def test_a_measured_fracture_from_files():
    d = ROOT / "examples" / "fractures"
    f = meniscus.Fracture.from_file(d / "aperture.asc")
    assert f.aperture.min() >= 0.0 and f.aperture.max() > 0.0
    pair = meniscus.Fracture.from_file(lower=d / "lower.csv", upper=d / "upper.csv", spacing=0.25)
    assert pair.lower.shape == pair.aperture.shape
    with pytest.raises(meniscus.InputError, match="nope.asc"):
        meniscus.Fracture.from_file(d / "nope.asc")


def test_validate_returns_the_measured_figures(tmp_path):
    r = meniscus.validate("contact-angle", quick=True, out=tmp_path, threads=2)
    assert r["study"] == "contact-angle" and r["quick"]
    angles = {k: v for k, v in r["figures"].items() if "angle_deg_ratio" in k}
    assert len(angles) == 4
    # The physics the study checks: the angle falls as the wall attracts more.
    assert angles["2d.angle_deg_ratio_0.1"] > 90.0 > angles["2d.angle_deg_ratio_2"]
    assert r["passed"] == all(c["passed"] for c in r["checks"])
    assert all((tmp_path / p).exists() for p in r["files"])
    with pytest.raises(meniscus.InputError, match="unknown study"):
        meniscus.validate("no-such-study")


def test_two_layers_between_plates_give_both_fluxes_as_arrays(tmp_path):
    # relperm-slit shortened: 100 relaxation steps, 400 of flow; both phases flow along +x
    # and the viscous resident (below) carries less than the invader.
    s = (
        meniscus.Scenario.builtin("relperm-slit")
        .set("phases[0].steps", 100)
        .set("phases[1].steps", 400)
        .set("phases[1].observers[2].steps", [400])
        .set("phases[1].observers[3].steps", [400])
    )
    out = tmp_path / "layers"
    meniscus.run(s, out=out, threads=1)
    flux = meniscus.table(out / "flux.csv")
    assert list(flux)[:3] == ["step", "time", "fluid"]
    assert flux["step"][-1] == 400 and len(flux["step"]) == 21
    assert flux["resident"][0] > 500 and flux["fluid"][0] > 500
    q_i, q_r = flux["flux_per_width"][-1], flux["resident_flux_per_width"][-1]
    assert 0 < q_r < q_i
    profile = meniscus.table(out / "profile.csv")
    assert np.all(profile["step"] == 400) and len(profile["z"]) >= 20
    with pytest.raises(ValueError, match="columns"):
        bad = tmp_path / "bad.csv"
        bad.write_text("a,b\n1,2\n3\n")
        meniscus.table(bad)


def test_retention_fits_a_capillary_runs_tables(tmp_path):
    # The `capillary` observer's tables of two stages at rest (g = -0.002 imbibing, -0.003
    # draining), their slices on van Genuchten curves of alpha 2 and 1.2, n = 3, Sr = 0.1.
    def vg(pc, alpha):
        return 0.1 + 0.9 * (1.0 + (alpha * pc) ** 3.0) ** (-(1.0 - 1.0 / 3.0))

    csv = ["step,time,g,samples,saturation,meniscus,height,bins_fitted,slope,"
           "hydrostatic_slope,pressure_at_meniscus,capillary_pressure"]
    prof = ["step,x,fill,band_fill,band_count,pressure,pressure_xx,capillary_pressure"]
    for g, steps, alpha in [(-0.002, (2000, 4000), 2.0), (-0.003, (6000, 8000), 1.2)]:
        for step in steps:
            csv.append(f"{step},0,{g},200,0.5,NaN,NaN,0,NaN,NaN,NaN,NaN")
            for b in range(40):
                pc = 0.05 * b
                prof.append(f"{step},{1.25 + 0.5 * b},{vg(pc, alpha)},0,0,0,0,{pc}")
    (tmp_path / "capillary.csv").write_text("\n".join(csv) + "\n")
    (tmp_path / "capillary_profile.csv").write_text("\n".join(prof) + "\n")
    r = meniscus.retention(tmp_path)
    assert [s["drainage"] for s in r["stages"]] == [False, True]
    assert all(s["settled"] for s in r["stages"])
    assert r["points"]["saturation"].shape == (72,)
    alphas = [f["van_genuchten"]["alpha"] for f in r["fits"]]
    assert abs(alphas[0] - 2.0) < 1e-3 and abs(alphas[1] - 1.2) < 1e-3
    assert (tmp_path / "retention_fit.csv").exists()
    fit = meniscus.table(tmp_path / "retention_fit.csv")
    assert list(fit["drainage"]) == [0.0, 1.0]
    with pytest.raises(meniscus.InputError, match="capillary.csv"):
        meniscus.retention(tmp_path / "nothing")
    with pytest.raises(meniscus.InputError, match="settle"):
        meniscus.retention(tmp_path, settle=-1.0)


def test_relperm_reads_layered_runs(tmp_path):
    # The plates of permeability-slit full of one fluid, and split at mid-gap into two of
    # equal viscosity: each layer carries its share of the single-phase flux, 0.5 at S = 0.5
    # (two-layer Poiseuille flow), already in the first steps of flow from rest.
    def short(name):
        s = meniscus.Scenario.builtin(name)
        s.set("phases.relax.steps", 100).set("phases.flow.steps", 600)
        return s

    single = tmp_path / "single"
    meniscus.run(short("permeability-slit"), out=single, threads=1)
    layers = tmp_path / "layers"
    two = short("relperm-slit").set("invasion.resident.viscosity", 1.0)
    meniscus.run(two.set("invasion.resident.below", 3.0), out=layers, threads=1)
    r = meniscus.relperm(single, [layers])
    p = r["points"]
    assert p["saturation"].shape == (1,)
    assert abs(p["saturation"][0] - 0.5) < 0.05
    assert abs(p["kr_resident"][0] / p["reference"][0] - 1.0) < 0.1
    assert abs(p["kr_resident"][0] + p["kr_invader"][0] - 1.0) < 0.1
    assert r["single_flux"] > 0.0
    with pytest.raises(meniscus.InputError, match="a two-fluid run"):
        meniscus.relperm(layers, [single])

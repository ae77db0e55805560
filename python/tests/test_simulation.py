"""Simulation: bitwise agreement with the Rust run, conservation, checkpoints, the GIL,
bad input."""

import subprocess
import threading
import time

import numpy as np
import pytest

import meniscus
from conftest import SMALL


def bits(a):
    """An array's exact bits (so -0.0 differs from 0.0 and any last-bit change shows)."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint64) if a.dtype == np.float64 else a


def assert_same_state(a, b):
    for what in ("positions", "velocities", "densities", "pressures", "kinds", "ids"):
        assert np.array_equal(bits(getattr(a, what)), bits(getattr(b, what))), what
    assert a.steps == b.steps and a.time == b.time and a.dt == b.dt


def test_steps_match_the_meniscus_command_bit_for_bit(small, cli, tmp_path):
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL)
    out = tmp_path / "cli"
    subprocess.run(
        [cli, "run", str(scenario), "--out", str(out), "--threads", "2", "--plain"],
        check=True,
        capture_output=True,
    )
    rust = meniscus.Simulation.load(out / "checkpoint.bin")
    assert rust.steps == 6
    sim = meniscus.Simulation(small, threads=1)
    sim.step(6)
    assert_same_state(sim, rust)


# The small scenario with a relaxation phase and an automatic time step re-evaluated every
# other step: the protocol's operators are part of what must agree.
RELAXED = SMALL.replace("dt = 0.02", "auto_dt = { safety = 0.5, every = 2 }").replace(
    "[output]", "[relax]\nsteps = 5\ndamp_every = 2\n\n[output]"
)


def test_a_relaxed_auto_dt_scenario_matches_the_meniscus_command(cli, tmp_path):
    scenario = tmp_path / "relaxed.toml"
    scenario.write_text(RELAXED)
    out = tmp_path / "cli"
    subprocess.run(
        [cli, "run", str(scenario), "--out", str(out), "--threads", "1", "--plain"],
        check=True,
        capture_output=True,
    )
    rust = meniscus.Simulation.load(out / "checkpoint.bin")
    sim = meniscus.Simulation(meniscus.Scenario.from_toml(RELAXED), threads=2)
    assert sim.steps == 0 and sim.time == 0.0  # the clock restarts after the relaxation
    assert np.abs(sim.velocities).max() == 0.0  # and the fluid is put at rest
    sim.step(6)
    assert_same_state(sim, rust)
    # Without the relaxation the state differs (the comparison can fail).
    raw = meniscus.Simulation(meniscus.Scenario.from_toml(RELAXED), threads=1, relax=False)
    raw.step(6)
    assert not np.array_equal(bits(raw.positions), bits(rust.positions))


def test_steps_match_the_run_driver_bit_for_bit(small, tmp_path):
    report = meniscus.run(small, out=tmp_path / "run", threads=1)
    assert report["steps"] == 6 and not report["interrupted"]
    rust = meniscus.Simulation.load(report["checkpoint"])
    sim = meniscus.Simulation(small, threads=2)
    sim.step(2)
    sim.step(4)
    assert_same_state(sim, rust)


def test_split_steps_and_thread_counts_agree(small):
    a = meniscus.Simulation(small, threads=1)
    a.step(5)
    b = meniscus.Simulation(small, threads=2)
    for _ in range(5):
        b.step()
    assert_same_state(a, b)


def periodic_box(n_side=14, seed=5):
    rng = np.random.default_rng(seed)
    xs = (np.arange(n_side) + 0.5) * (4.2 / n_side)
    x, y = np.meshgrid(xs, xs)
    pos = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    vel = np.column_stack([rng.normal(0, 0.05, (x.size, 2)), np.zeros(x.size)])
    return pos, vel


def box_sim(pos, vel, kinds=None, **kw):
    args = dict(
        kind_table=[
            {"name": "light", "mass": 1.0, "viscosity": 0.5, "mobile": True},
            {"name": "heavy", "mass": 2.5, "viscosity": 1.0, "mobile": True},
        ],
        interactions=np.array([[0.003, 0.001], [0.001, 0.004]]),
        dim=2,
        lo=[0.0, 0.0],
        hi=[4.2, 4.2],
        periodic=[True, True],
        eos={"kt": 0.08, "attraction": 0.0075, "covolume": 0.017},
        dt=0.01,
        threads=1,
    )
    args.update(kw)
    if kinds is None:
        kinds = np.arange(len(pos)) % 2
    return meniscus.Simulation.from_arrays(pos, kinds, velocities=vel, **args)


def momentum(sim):
    m = sim.masses[sim.mobile]
    return (m[:, None] * sim.velocities[sim.mobile]).sum(axis=0)


def test_momentum_is_conserved_in_a_periodic_box():
    pos, vel = periodic_box()
    sim = box_sim(pos, vel)
    p0 = momentum(sim)
    scale = (sim.masses[:, None] * np.abs(sim.velocities)).sum()
    assert np.abs(p0).max() > 1e-3 * scale  # a moving box, not a trivial zero
    sim.step(40)
    p1 = momentum(sim)
    assert np.abs(p1 - p0).max() <= 1e-12 * scale, (p0, p1)
    # The dict agrees with numpy.
    assert np.allclose(sim.diagnostics()["momentum"], p1, rtol=0, atol=1e-14 * scale)
    # And the particles did move.
    assert not np.array_equal(np.sort(sim.positions[:, 0]), np.sort(pos[:, 0]))


def test_ids_follow_particles_across_the_cell_sort():
    pos, vel = periodic_box()
    sim = box_sim(pos, vel * 0)
    sim.step(1)
    order = np.argsort(sim.ids)
    # After one step from rest, each particle is still near where it started.
    assert np.abs(sim.positions[order] - pos).max() < 0.01
    assert sorted(sim.ids.tolist()) == list(range(len(pos)))


def test_a_checkpoint_round_trips_bit_for_bit(small, tmp_path):
    sim = meniscus.Simulation(small, threads=1)
    sim.step(3)
    path = tmp_path / "state.bin"
    sim.save(path)
    back = meniscus.Simulation.load(path, threads=2)
    assert_same_state(sim, back)
    assert np.array_equal(bits(sim.accelerations), bits(back.accelerations))
    sim.step(3)
    back.step(3)
    assert_same_state(sim, back)


def test_a_corrupted_checkpoint_is_refused(small, tmp_path):
    sim = meniscus.Simulation(small, threads=1)
    path = tmp_path / "state.bin"
    sim.save(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(meniscus.CheckpointError, match="checksum") as e:
        meniscus.Simulation.load(path)
    assert e.value.path == str(path)
    with pytest.raises(meniscus.CheckpointError):
        meniscus.Simulation.load(tmp_path / "missing.bin")


def test_step_releases_the_gil():
    # Big enough that a step takes a good fraction of a second.
    n_side = 78
    xs = (np.arange(n_side) + 0.5) * (12.0 / n_side)
    x, y = np.meshgrid(xs, xs)
    pos = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    sim = box_sim(pos, None, np.zeros(len(pos), int), lo=[0.0, 0.0], hi=[12.0, 12.0])
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.002)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    start = time.perf_counter()
    sim.step(40)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    assert end - start > 0.1, "the step was too short to tell"
    # Holding the GIL, the counter could not tick at all during the call.
    assert len(during) >= 10, (len(during), end - start)


def test_bad_arrays_raise_and_change_nothing():
    pos, vel = periodic_box()
    sim = box_sim(pos, vel)
    sim.step(2)
    before = (sim.positions.copy(), sim.velocities.copy(), sim.ids.copy(), sim.steps)

    def unchanged():
        assert np.array_equal(bits(sim.positions), bits(before[0]))
        assert np.array_equal(bits(sim.velocities), bits(before[1]))
        assert np.array_equal(sim.ids, before[2]) and sim.steps == before[3]

    new = np.array([[0.3, 0.2, 0.0], [1.0, 1.1, 0.0]])
    with pytest.raises(meniscus.InputError, match=r"positions: expected shape \(n, 3\)"):
        sim.add_particles(new[:, :2], [0, 0])
    unchanged()
    with pytest.raises(meniscus.InputError, match="dtype int64"):
        sim.add_particles(np.array([[1, 1, 0]]), [0])
    unchanged()
    nan = new.copy()
    nan[1, 0] = np.nan
    with pytest.raises(meniscus.InputError, match="row 1 is not finite"):
        sim.add_particles(nan, [0, 1])
    unchanged()
    with pytest.raises(meniscus.InputError, match="particle 1 has kind 7"):
        sim.add_particles(new, [0, 7])
    unchanged()
    with pytest.raises(meniscus.InputError, match="`water`, which is not one of: light, heavy"):
        sim.add_particles(new, ["light", "water"])
    unchanged()
    with pytest.raises(meniscus.InputError, match=r"kinds: expected shape \(2,\)"):
        sim.add_particles(new, [0])
    unchanged()
    with pytest.raises(meniscus.InputError, match="z = 0.5 in a 2D"):
        sim.add_particles(new + [0, 0, 0.5], [0, 0])
    unchanged()
    with pytest.raises(meniscus.InputError, match="velocities"):
        sim.set_velocities(np.zeros((3, 3)))
    unchanged()
    # Valid input is taken, with new ids.
    sim.add_particles(new, ["heavy", "light"])
    assert len(sim) == len(pos) + 2
    assert set(sim.ids.tolist()) == set(range(len(pos) + 2))


def test_from_arrays_checks_its_settings_by_key():
    pos, vel = periodic_box()
    with pytest.raises(meniscus.ScenarioError) as e:
        box_sim(pos, vel, eos={"kt": -1.0, "attraction": 0.0075, "covolume": 0.017})
    assert e.value.key == "eos.kt"
    with pytest.raises(meniscus.InputError, match="symmetric"):
        box_sim(pos, vel, interactions=np.array([[0.003, 0.001], [0.002, 0.004]]))
    with pytest.raises(meniscus.InputError, match=r"\(2, 2\) matrix"):
        box_sim(pos, vel, interactions=np.zeros((3, 3)))


def test_from_arrays_takes_walls_in_the_scenario_form():
    pos, _ = periodic_box()
    pos[:, 1] = pos[:, 1] * 0.5 + 1.0
    sim = box_sim(
        pos,
        None,
        periodic=[True, False],
        gravity=[0.0, -0.05],
        walls=[
            {"type": "plane", "point": [0.0, 0.5], "normal": [0.0, 1.0]},
            {"type": "plane", "point": [0.0, 4.0], "normal": [0.0, -1.0]},
        ],
    )
    sim.step(200)
    assert sim.positions[:, 1].min() >= 0.5  # the floor held against gravity


def test_a_fault_raises_step_error_and_leaves_the_simulation_unchanged():
    pos, vel = periodic_box()
    sim = box_sim(pos, vel, dt=0.01)
    sim.step(2)
    before = sim.positions.copy()
    # A velocity far beyond anything stable: the next steps blow up.
    sim.set_velocities(vel * 1e150)
    v = sim.velocities.copy()
    with pytest.raises(meniscus.StepError) as e:
        sim.step(50)
    assert e.value.fault and e.value.step is not None
    assert e.value.steps_done < 50
    assert sim.steps == 2
    assert np.array_equal(bits(sim.positions), bits(before))
    assert np.array_equal(bits(sim.velocities), bits(v))


def test_a_panic_becomes_an_exception():
    with pytest.raises(meniscus.InternalError, match="deliberate panic"):
        meniscus._meniscus._panic_for_test()


def test_an_invasion_is_not_a_simulation():
    with pytest.raises(meniscus.ScenarioError, match="meniscus.run"):
        meniscus.Simulation(meniscus.Scenario.builtin("quickstart"))


def test_diagnostics_count_kinds(small):
    sim = meniscus.Simulation(small, threads=1)
    d = sim.diagnostics()
    assert d["count_per_kind"] == {"liquid": len(sim)}
    assert d["particles"] == len(sim) and d["steps"] == 0
    m = sim.masses
    ke = 0.5 * (m * (sim.velocities**2).sum(axis=1)).sum()
    assert abs(d["kinetic_energy"] - ke) <= 1e-12 * ke
    assert d["max_density"] == sim.densities.max()


def test_reflecting_surfaces_hold_a_3d_fluid_and_bad_grids_are_named():
    rng = np.random.default_rng(3)
    n = 300
    pos = np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 4, n), rng.uniform(1.1, 2.3, n)])
    vel = np.column_stack([np.zeros(n), np.zeros(n), rng.normal(0, 0.5, n)])
    sim = meniscus.Simulation.from_arrays(
        pos,
        np.zeros(n, dtype=np.int64),
        velocities=vel,
        kind_table=[{"name": "water", "mass": 1.0, "viscosity": 1.0, "mobile": True}],
        interactions=np.array([[0.001]]),
        dim=3,
        lo=[0.0, 0.0, 0.0],
        hi=[4.0, 4.0, 3.0],
        periodic=[True, True, False],
        eos={"kt": 0.1, "attraction": 0.013, "covolume": 0.022},
        dt=0.01,
        gravity=[0.0, 0.0, -0.5],
        threads=1,
    )
    x = np.arange(16) * 0.25
    lower = np.tile(1.0 + 0.1 * np.sin(2 * np.pi * x / 4.0), (16, 1))
    upper = np.full((16, 16), 2.4)
    with pytest.raises(meniscus.InputError, match="lower surface"):
        sim.set_surfaces(upper, lower, spacing=(0.25, 0.25))
    with pytest.raises(meniscus.InputError, match="bounce"):
        sim.set_surfaces(lower, upper, spacing=(0.25, 0.25), bounce="sticky")
    with pytest.raises(meniscus.InputError, match="shape"):
        sim.set_surfaces(lower, upper[:8], spacing=(0.25, 0.25))
    sim.set_surfaces(lower, upper, spacing=(0.25, 0.25))
    bounced = 0
    for _ in range(50):
        sim.step(2)
        bounced += sim.surface_bounces
        p = sim.positions
        assert p[:, 2].max() <= 2.4
        assert (p[:, 2] >= 1.0 + 0.1 * np.sin(2 * np.pi * p[:, 0] / 4.0) - 1e-3).all()
    assert bounced > 0
    sim.set_boundary_pressure_floor(0.0)
    with pytest.raises(meniscus.InputError, match="finite"):
        sim.set_boundary_pressure_floor(float("nan"))
    sim.set_surfaces(None)

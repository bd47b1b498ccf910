"""The module's API: calibrate as `granite calibrate --json`, cases read, edited and written back,
the particles as views of the engine's records, the contacts (their stress is the run's), an
on_output that ends a stage, the history as a DataFrame, the GIL released while stepping."""
import json
import threading

import granite
import numpy as np
import pytest

from conftest import example, granite_cli


def test_calibrate_returns_what_the_cli_prints():
    cli = json.loads(granite_cli("calibrate", "--young", "5e5kgf/cm2", "--poisson", "0.2", "--radius", "1e-2cm",
                                 "--pressure", "5kgf/cm2", "--friction-angle", "25", "--json").stdout)
    py = granite.calibrate(young="5e5kgf/cm2", poisson=0.2, radius="1e-2cm", pressure="5kgf/cm2", friction_angle=25)
    assert py == cli
    assert list(py) == list(cli)  # the same order too
    general = granite.calibrate(young=4.9e10, poisson=0.2, radius=1e-4, pressure="490kPa", coordination=6,
                                solid_fraction=0.64)
    assert general["packing"] == "general" and general["normal_stiffness"] > 0


def test_calibrate_refuses_bad_values_by_keyword():
    with pytest.raises(granite.InputError, match="missing young"):
        granite.calibrate(poisson=0.2, radius=1e-4, pressure=1e5)
    with pytest.raises(ValueError, match="poisson must be in"):
        granite.calibrate(young=1e9, poisson=0.7, radius=1e-4, pressure=1e5)


def test_a_case_written_back_reads_as_the_same_case(tmp_path):
    case = granite.Case.from_toml(example("triaxial-random.toml"))
    case["material"][0]["friction_angle"] = 30
    case["stage"].append({"name": "hold", "steps": 100})
    case.write(tmp_path / "again.toml")
    again = granite.Case.from_toml(tmp_path / "again.toml")
    assert again.data == case.data
    assert again.validate() == []
    granite_cli("run", tmp_path / "again.toml", "--out", tmp_path / "out", "--set", "packing.count=60")


def test_particle_arrays_are_read_only_views_in_store_order():
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")))
    sim.run_stage(0)
    x = sim.unwrapped_positions
    assert x.shape == (300, 3) and not x.flags.writeable and not x.flags.owndata
    with pytest.raises(ValueError):
        x[0, 0] = 1.0
    assert sorted(sim.ids.tolist()) == list(range(300))
    assert np.all((sim.radii >= 0.8e-4) & (sim.radii <= 1.2e-4))
    # the view follows the run: the same memory, moved on
    before = x.copy()
    sim.step(50)
    assert not np.array_equal(before, x)
    # wrapped positions lie in the cell
    s = np.linalg.solve(sim.cell, sim.positions.T)
    assert np.all((s >= 0) & (s < 1))
    # Newton: the contact forces sum to the particles' resultants (no gravity, no walls)
    assert np.linalg.norm(sim.forces.sum(axis=0)) < 1e-9 * np.abs(sim.forces).sum()


def test_contacts_give_the_measured_stress():
    case = granite.Case.from_toml(example("fcc-lode-shear.toml"))
    case["stage"][1]["strain"]["value"] = 0.0005
    sim = granite.Simulation(case)
    sim.run()
    c = sim.contacts
    assert c["step"] == sim.history["step"][-1]
    walls = c["wall"] >= 0
    assert not walls.any()
    # Love-Weber: sigma = (1/V) sum f_j (x) l, compression positive
    volume = abs(np.linalg.det(sim.cell))
    stress = np.einsum("ci,cj->ij", c["force"], c["branch"]) / volume
    assert np.allclose(stress, sim.stress, rtol=1e-9, atol=1e-9 * np.abs(sim.stress).max())
    # the force splits along the branch and across it
    n = c["branch"] / np.linalg.norm(c["branch"], axis=1)[:, None]
    assert np.allclose(np.einsum("ci,ci->c", c["tangential_force"], n), 0, atol=1e-12 * np.abs(c["force"]).max())
    assert np.allclose(c["normal_force"] + c["tangential_force"], c["force"])
    # the law's history: Mindlin-Deresiewicz's turning points and loading branch
    state = c["state"]
    declared = granite.law_histories()["mindlin-deresiewicz"]
    assert list(state) == [name for name, _, _ in declared]
    assert all(state[name].shape == ((len(c["i"]),) if width == 1 else (len(c["i"]), width)) for name, width, _ in declared)
    assert set(state) >= {"spring", "turning_points", "turning_count", "turning_direction"}
    assert state["turning_points"].shape == (len(c["i"]), 8)
    assert set(np.unique(state["turning_direction"])) <= {-1.0, 0.0, 1.0}
    assert c["sliding"].dtype == bool
    assert sim.coordination == pytest.approx(2 * len(c["i"]) / len(sim.ids), rel=1e-12)


def test_on_output_ends_a_stage_on_the_users_criterion():
    case = granite.Case.from_toml(example("triaxial-random.toml"))
    rows = []

    def stop_at_q(row):
        rows.append(row)
        return row["stage"] == "shear" and row["q"] > 0.5 * row["p"]

    sim = granite.Simulation(case, on_output=stop_at_q)
    sim.run()
    assert sim.stages[1]["ended_by"] == "observer"
    assert rows[-1]["q"] > 0.5 * rows[-1]["p"]
    shear = [r for r in rows if r["stage"] == "shear"]
    assert all(r["q"] <= 0.5 * r["p"] for r in shear[:-2])  # it went no further than the criterion
    assert set(rows[0]) == set(sim.history)


def test_history_to_pandas():
    pandas = pytest.importorskip("pandas")
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")))
    sim.run_stage("isotropic")
    frame = sim.history.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert len(frame) == len(sim.history["step"]) and frame["p"].iloc[-1] == sim.p


def test_the_gil_is_released_while_the_engine_steps():
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")), threads=1)
    counted = []
    done = threading.Event()

    def count():
        while not done.is_set():
            counted.append(1)

    counter = threading.Thread(target=count)
    counter.start()
    try:
        before = len(counted)
        sim.run()
        during = len(counted) - before
    finally:
        done.set()
        counter.join()
    assert during > 1000  # the counter ran while the engine stepped


def test_a_running_simulation_is_read_from_its_on_output_only():
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")), threads=1)
    seen, errors = [], []

    def on_output(row):
        seen.append(sim.unwrapped_positions[0, 0])  # reading from the callback is fine
        try:
            sim.run()
        except RuntimeError as e:
            errors.append(str(e))
        return False

    sim.on_output = on_output
    reader_errors = []
    done = threading.Event()

    def read_meanwhile():
        while not done.is_set():
            try:
                sim.history
            except RuntimeError as e:
                reader_errors.append(str(e))

    reader = threading.Thread(target=read_meanwhile)
    reader.start()
    try:
        sim.run()
    finally:
        done.set()
        reader.join()
    assert seen and errors and "not from on_output" in errors[0]
    assert reader_errors and "running in another thread" in reader_errors[0]
    assert sim.finished and len(sim.history["step"]) == len(seen)  # every row went through on_output

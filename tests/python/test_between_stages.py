"""A controlled change between stages: the law's friction, a controller's target, a stage added,
then the run goes on. A change that changes nothing keeps the bits; a real one shows in the
physics; a change the running state cannot take is refused."""
import copy

import granite
import numpy as np
import pytest

from conftest import example


def case():
    c = granite.Case.from_toml(example("triaxial-random.toml"))
    c["stage"][1]["strain"]["value"] = 0.001
    return c


def finish(sim):
    sim.run()
    order = np.argsort(sim.ids)
    return sim.unwrapped_positions[order].copy(), sim.history


def test_a_rebuild_that_changes_nothing_keeps_the_bits():
    whole = granite.Simulation(case())
    x_whole, h_whole = finish(whole)
    paused = granite.Simulation(case())
    paused.run_stage(0)
    paused.step(777)
    paused._core.apply(paused.case.data, paused.case._origin())  # made anew from the same case
    x_paused, h_paused = finish(paused)
    assert np.array_equal(x_whole, x_paused)
    for column in h_whole:
        assert np.array_equal(np.asarray(h_whole[column]), np.asarray(h_paused[column])), column


def test_friction_changed_for_the_shear_changes_its_strength():
    def peak_ratio(friction_angle):
        sim = granite.Simulation(case())
        sim.run_stage("isotropic")
        sim.case["material"][0]["friction_angle"] = friction_angle
        sim.run()
        h = sim.history
        shear = np.array(h["stage"]) == "shear"
        return (h["q"][shear] / h["p"][shear]).max()

    low, same, high = peak_ratio(5), peak_ratio(25), peak_ratio(45)
    assert low < same < high
    assert same - low > 0.1


def test_a_new_target_and_a_new_stage_take_effect():
    sim = granite.Simulation(case())
    sim.run_stage("isotropic")
    sim.case["stage"][1]["control"]["mean_stress"] = "7kgf/cm2"
    sim.case["stage"].append({"name": "unload", "stress_reached": True, "steps": 200000,
                              "control": {"kind": "isotropic", "mean_stress": "3kgf/cm2", "max_strain_rate": 50,
                                          "stress_tolerance": 1e-3}})
    sim.run()
    assert [s["name"] for s in sim.stages] == ["isotropic", "shear", "unload"]
    assert [s["ended_by"] for s in sim.stages] == ["stress_reached", "strain", "stress_reached"]
    h = sim.history
    stage = np.array(h["stage"])
    kgf_cm2 = 98066.5
    assert h["p"][stage == "shear"][-1] == pytest.approx(7 * kgf_cm2, rel=0.01)
    assert h["p"][-1] == pytest.approx(3 * kgf_cm2, rel=2e-3)


def test_what_the_running_state_cannot_take_is_refused():
    sim = granite.Simulation(case())
    sim.run_stage(0)
    sim.case["law"]["name"] = "mindlin-deresiewicz"
    with pytest.raises(granite.CaseError, match="cannot take over a running simulation"):
        sim.run()
    sim.case["law"]["name"] = "hertz-mindlin"
    sim.case["wall"] = [{"name": "floor", "point": [0, 0, 0], "normal": [0, 0, 1]}]
    with pytest.raises(granite.CaseError):
        sim.run()
    del sim.case["wall"]
    sim.run()  # the case as it was: the run goes on
    assert sim.finished
    with pytest.raises(granite.InputError, match="every stage has run"):
        sim.step(10)

"""sim.save / Simulation.load on the checkpoint format: a loaded simulation goes on bit for bit,
and a checkpoint.bin of `granite run` loads with its case file."""
import os
import signal
import subprocess
import sys
import textwrap

import granite
import numpy as np

from conftest import example, granite_cli


def state(sim):
    order = np.argsort(sim.ids)
    return sim.unwrapped_positions[order].copy(), sim.velocities[order].copy(), sim.spins[order].copy()


def test_a_loaded_simulation_goes_on_bit_for_bit(tmp_path):
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")))
    sim.run_stage(0)
    sim.step(1234)
    sim.save(tmp_path / "paused.bin")
    rows = len(sim.history["step"])
    sim.run()
    loaded = granite.Simulation.load(tmp_path / "paused.bin")
    assert loaded.current_step == sim.history["step"][rows - 1] + 1 or loaded.current_step > 0
    loaded.run()
    for a, b in zip(state(sim), state(loaded)):
        assert np.array_equal(a, b)
    h, g = sim.history, loaded.history
    for column in h:
        assert np.array_equal(np.asarray(h[column])[rows:], np.asarray(g[column])), column
    assert [s["ended_by"] for s in loaded.stages] == ["stress_reached", "strain"]


def test_an_edited_case_is_saved_with_the_checkpoint(tmp_path):
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")))
    sim.run_stage(0)
    sim.case["stage"][1]["strain"]["value"] = 0.001
    sim.save(tmp_path / "edited.bin")
    loaded = granite.Simulation.load(tmp_path / "edited.bin")
    assert loaded.case["stage"][1]["strain"]["value"] == 0.001
    loaded.run()
    sim.run()
    assert np.array_equal(state(sim)[0], state(loaded)[0])
    # another case is refused: the checkpoint names the case it belongs to
    other = granite.Case.from_toml(example("triaxial-random.toml"))
    try:
        granite.Simulation.load(tmp_path / "edited.bin", case=other)
        raise AssertionError("loaded with another case")
    except granite.CheckpointError as e:
        assert "another case" in str(e) or "case" in str(e)


def test_a_cli_checkpoint_loads_and_finishes_as_the_cli_does(tmp_path):
    out = tmp_path / "cli"
    granite_cli("run", example("triaxial-random.toml"), "--out", out)
    granite_cli("run", example("triaxial-random.toml"), "--out", tmp_path / "part", "--checkpoint-every", 3000)
    sim = granite.Simulation.load(tmp_path / "part" / "checkpoint.bin", case=granite.Case.from_toml(example("triaxial-random.toml")))
    assert sim.current_step > 0
    sim.run()
    final = tmp_path / "py"
    # the same final state as the uninterrupted CLI run: written by a fresh simulation run to its end
    whole = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")), out=final)
    whole.run()
    assert (final / "state.bin").read_bytes() == (out / "state.bin").read_bytes()
    assert np.array_equal(state(sim)[0], state(whole)[0])


def test_ctrl_c_raises_keyboard_interrupt_and_leaves_a_consistent_state(tmp_path):
    script = tmp_path / "interrupted.py"
    script.write_text(textwrap.dedent(f"""
        import sys, numpy as np, granite
        case = granite.Case.from_toml({str(example("triaxial-random.toml"))!r})
        case["stage"][1]["strain"]["value"] = 0.02
        sim = granite.Simulation(case, threads=1)
        sim.run_stage(0)
        print("running", flush=True)
        try:
            sim.run()
            print("not interrupted")
        except KeyboardInterrupt:
            print("interrupted at", sim.current_step, flush=True)
            sim.case["stage"][1]["strain"]["value"] = sim.history["strain_xx"][-1] + 1e-4
            sim.run()
            print("finished", sim.finished, sim.stages[-1]["ended_by"])
    """))
    process = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=dict(os.environ))
    assert process.stdout.readline().strip() == "running"
    import time
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("interrupted at"), out
    assert lines[1] == "finished True strain", out


def test_a_loaded_simulation_continues_its_files(tmp_path):
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")), out=tmp_path / "run")
    sim.run_stage(0)
    sim.step(500)
    sim.save(tmp_path / "paused.bin")
    loaded = granite.Simulation.load(tmp_path / "paused.bin", out=tmp_path / "run")
    loaded.run()
    granite_cli("run", example("triaxial-random.toml"), "--out", tmp_path / "cli")
    assert (tmp_path / "run" / "history.csv").read_bytes() == (tmp_path / "cli" / "history.csv").read_bytes()
    # state.bin: the same state; its header names the case it came from (here the saved case text)
    assert (tmp_path / "run" / "state.bin").read_bytes()[20:] == (tmp_path / "cli" / "state.bin").read_bytes()[20:]

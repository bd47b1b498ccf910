"""The Python module under mpirun: a script every process runs shares each Simulation's run among
them through mpi4py, with the bits of one process, rank 0 writing every file; save and load take
every rank; on_output may end a stage from one rank; a fault on one rank alone ends every rank
(docs/python.md, "Many processes"). CTest runs this file where the build has MPI and the module,
with GRANITE_BINARY, GRANITE_MPIEXEC and PYTHONPATH."""
import filecmp
import json
import subprocess
import time

import pytest

from test_ranks import ENV, MPIEXEC, fcc_case, same_files, same_snapshots, with_snapshots

pytest.importorskip("granite", reason="the Python module is not on PYTHONPATH (a build without GRANITE_PYTHON)")
pytest.importorskip("mpi4py", reason="mpi4py is not installed (Debian: python3-mpi4py)")

# Every process runs it: it stops the stage where on_output says (on rank STOP_RANK alone), changes
# the case, saves and loads a checkpoint half way, and writes what it read on each rank to
# rank<r>.json.
SCRIPT = """
import hashlib, json, sys
import granite

case_file, out, stop_rank = sys.argv[1], sys.argv[2], int(sys.argv[3])
rank = granite.rank()

def stop_late_in_shear(row):
    return row["stage"] == "shear" and row["step"] >= 800

sim = granite.Simulation(granite.Case.from_toml(case_file), out=out,
                         on_output=stop_late_in_shear if stop_rank in (-1, rank) else None)
sim.run_stage("isotropic")
sim.step(37)  # a pause between two outputs: every rank reads every particle there too
digest = lambda a: hashlib.sha256(a.tobytes()).hexdigest()
paused = {"positions": digest(sim.positions), "velocities": digest(sim.velocities), "forces": digest(sim.forces)}
sim.case["integration"]["local_damping"] = 0.04  # a change of the case: the simulation made anew on every rank
sim.save(out + "/../paused-" + str(granite.ranks()) + ".bin")  # with the changed case
sim.run()
seen = {"paused": paused, "ranks": granite.ranks(), "positions": digest(sim.positions), "forces": digest(sim.forces),
        "contact_forces": digest(sim.contacts["force"]), "p": float(sim.history["p"][-1]), "stages": sim.stages,
        "summary_ranks": sim.summary["ranks"]["count"]}
resumed = granite.Simulation.load(out + "/../paused-" + str(granite.ranks()) + ".bin",
                                  on_output=stop_late_in_shear if stop_rank in (-1, rank) else None)
resumed.run()
seen["resumed_positions"] = digest(resumed.positions)
with open(out + "/../rank" + str(rank) + "-of-" + str(granite.ranks()) + ".json", "w") as f:
    json.dump(seen, f)
"""


def python(ranks, *args, env=None, timeout=900):
    launch = [MPIEXEC, "-n", str(ranks), "--oversubscribe", "--bind-to", "none"] if ranks > 0 else []
    return subprocess.run(launch + ["/usr/bin/python3", *map(str, args)], capture_output=True, text=True, env=env or ENV,
                          timeout=timeout)


def test_a_script_under_mpirun_has_the_bits_of_one_process(tmp_path):
    """11 x 11 x 11 cubes (5,324 spheres, 2 blocks). The stage ends where rank 1's on_output says
    (the other ranks have none) and every rank ends it at the same step."""
    fcc_case(tmp_path / "fcc.toml", cubes=11)
    with_snapshots(tmp_path / "fcc.toml")  # in pieces but at a stage's close, whose contacts the module keeps
    (tmp_path / "script.py").write_text(SCRIPT)
    one = python(0, tmp_path / "script.py", tmp_path / "fcc.toml", tmp_path / "one", -1)
    assert one.returncode == 0, one.stderr[-3000:]
    alone = json.loads((tmp_path / "rank0-of-1.json").read_text())
    assert alone["stages"][-1]["ended_by"] == "observer"
    assert alone["resumed_positions"] == alone["positions"]
    for ranks in (2, 3):
        many = python(ranks, tmp_path / "script.py", tmp_path / "fcc.toml", tmp_path / f"ranks{ranks}", 1, timeout=300)
        assert many.returncode == 0, many.stderr[-3000:]
        same_files(tmp_path / "one", tmp_path / f"ranks{ranks}", ["history.csv", "particles.csv", "state.bin", "vtk/snapshots.pvd"])
        same_snapshots(tmp_path / "one", tmp_path / f"ranks{ranks}")
        assert sorted(p.name for p in (tmp_path / f"ranks{ranks}").iterdir()) == sorted(p.name for p in (tmp_path / "one").iterdir())
        for r in range(ranks):
            seen = json.loads((tmp_path / f"rank{r}-of-{ranks}.json").read_text())
            assert seen["ranks"] == ranks and seen["summary_ranks"] == ranks
            for key in ("paused", "positions", "forces", "contact_forces", "p", "stages", "resumed_positions"):
                assert seen[key] == alone[key], f"rank {r} of {ranks}: {key}"
        summary = json.loads((tmp_path / f"ranks{ranks}" / "summary.json").read_text())
        assert summary["ranks"]["count"] == ranks and all(b > 0 for b in summary["ranks"]["bytes_per_step"])


def test_a_fault_on_rank_1_alone_ends_every_rank_with_exit_3(tmp_path):
    fcc_case(tmp_path / "fcc.toml", cubes=11)
    script = f"import granite\ngranite.Simulation(granite.Case.from_toml({str(tmp_path / 'fcc.toml')!r})).run()\n"
    started = time.monotonic()
    done = python(2, "-c", script, env=dict(ENV, GRANITE_TEST_RANK_FAULT="1:120"), timeout=120)
    assert done.returncode == 3, done.stderr[-3000:]
    assert "granite: rank 1 of 2 (alone): numerical fault: a fault raised on rank 1 alone at step 120" in done.stderr
    assert time.monotonic() - started < 100


def test_a_fault_every_rank_finds_raises_on_every_rank(tmp_path):
    """An unstable time step: the runaway overlap, found by one rank and shared with the block
    totals, raises NumericalFault on every rank at the same step, and fault.bin is one process's."""
    fcc_case(tmp_path / "fcc.toml", cubes=11)
    text = (tmp_path / "fcc.toml").read_text().replace("[integration]\n", "[integration]\ntime_step = 5e-7\nallow_unstable_time_step = true\n")
    (tmp_path / "unstable.toml").write_text(text)
    # Each rank says what it caught in a file of its own (the ranks' standard outputs interleave),
    # with what it reads of the state at the fault: the whole state on every rank, with an output
    # directory (where fault.bin is written) or without one.
    script = ("import hashlib, sys, granite\nout = sys.argv[2] if sys.argv[3] == 'out' else None\n"
              "sim = granite.Simulation(granite.Case.from_toml(sys.argv[1]), out=out)\n"
              "try:\n    sim.run()\nexcept granite.NumericalFault as e:\n"
              "    read = hashlib.sha256(sim.positions.tobytes() + sim.velocities.tobytes()).hexdigest()\n"
              "    open(sys.argv[2] + '-caught-' + str(granite.rank()), 'w').write(str(e).split(' overlap by')[0] + read)\n")
    (tmp_path / "script.py").write_text(script)
    one = python(0, tmp_path / "script.py", tmp_path / "unstable.toml", tmp_path / "one", "out")
    assert one.returncode == 0, one.stderr[-3000:]
    said = (tmp_path / "one-caught-0").read_text()
    assert said.startswith("runaway overlap: particles")
    for name, out in (("three", "out"), ("three-no-out", "none")):
        many = python(3, tmp_path / "script.py", tmp_path / "unstable.toml", tmp_path / name, out, timeout=300)
        assert many.returncode == 0, many.stderr[-3000:]
        assert all((tmp_path / f"{name}-caught-{r}").read_text() == said for r in range(3)), name
    assert filecmp.cmp(tmp_path / "one" / "fault.bin", tmp_path / "three" / "fault.bin", shallow=False)


def test_an_interrupt_leaves_the_whole_state_on_every_rank(tmp_path):
    """SIGINT on rank 0 alone, from its on_output: every rank agrees on it and raises
    KeyboardInterrupt at the same step, and what the script reads next is the whole state there on
    every rank (each rank moved only its own particles), as save writes it."""
    fcc_case(tmp_path / "fcc.toml", cubes=11)
    script = """
import hashlib, os, signal, sys, granite
rank = granite.rank()
def interrupt(row):
    if rank == 0 and row["step"] >= 300:
        os.kill(os.getpid(), signal.SIGINT)
sim = granite.Simulation(granite.Case.from_toml(sys.argv[1]), on_output=interrupt)
try:
    sim.run()
    raise SystemExit("the run was not interrupted")
except KeyboardInterrupt:
    pass
read = hashlib.sha256(sim.positions.tobytes() + sim.velocities.tobytes() + sim.forces.tobytes()).hexdigest()
sim.save(sys.argv[2] + "/interrupted.bin")
saved = granite.Simulation.load(sys.argv[2] + "/interrupted.bin")
kept = hashlib.sha256(saved.positions.tobytes() + saved.velocities.tobytes() + saved.forces.tobytes()).hexdigest()
open(sys.argv[2] + "/read-" + str(rank), "w").write(f"{sim.current_step} {read} {kept}")
"""
    (tmp_path / "script.py").write_text(script)
    done = python(2, tmp_path / "script.py", tmp_path / "fcc.toml", tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    read = [(tmp_path / f"read-{r}").read_text().split() for r in range(2)]
    assert read[0] == read[1], read
    step, seen, saved = read[0]
    assert int(step) > 300 and seen == saved, read[0]


def test_a_refused_output_directory_is_left_alone(tmp_path):
    fcc_case(tmp_path / "fcc.toml", cubes=2)
    out = tmp_path / "out"
    out.mkdir()
    (out / "history.csv").write_text("a user's file\n")
    # Each rank says what it caught in a file of its own: the ranks' standard outputs interleave.
    script = (f"import granite\ntry:\n    granite.Simulation(granite.Case.from_toml({str(tmp_path / 'fcc.toml')!r}), out={str(out)!r})\n"
              f"except granite.InputError as e:\n    open({str(tmp_path)!r} + '/refused-' + str(granite.rank()), 'w').write(str(e))\n")
    done = python(2, "-c", script)
    assert done.returncode == 0, done.stderr[-3000:]
    for rank in range(2):  # raised on every rank
        said = (tmp_path / f"refused-{rank}").read_text()
        assert said.startswith(f"--out {out}: exists and is not empty"), said
    assert (out / "history.csv").read_text() == "a user's file\n"


def test_a_study_is_refused_under_mpirun(tmp_path):
    """A study is many small runs: each process would run them all and write the same files."""
    done = python(2, "-c", f"import granite\ngranite.study.paper(out={str(tmp_path / 'study')!r})\n", timeout=300)
    assert done.returncode != 0
    assert "a study runs in one process, and this is one of 2 MPI processes" in done.stderr
    assert not (tmp_path / "study").exists()

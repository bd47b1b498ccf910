#!/usr/bin/python3
"""The Python module's overhead: one case run by `granite run` and by a Python script with an
on_output callback, interleaved (CLI, Python, CLI, Python, ...), each timed as a whole process
and by its stages' wall time (summary.json's wall_time_stages, the time stepping).

The case is benchmark B1's FCC array (bench/README.md) at 4 n^3 spheres (default n = 20: 32,000),
Hertz-Mindlin, sheared at a constant velocity gradient for the given steps with a history row
every 100 steps, no VTK. The script's callback reads each row (q/p) and the sphere positions
(a view, no copy). Prints each run's times, the medians and their ratios (Python / CLI), the whole process's last.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--cubes 20] [--steps 2000] [--threads 1] [--repeats 3]
        [--ranks P]

With --ranks P both run under `mpirun -n P` (the script through mpi4py, docs/python.md, "Many
processes"), each rank with --threads threads.

With --callgrind DIR, it counts instead the instructions both spend inside the runner
(engine::run_stages, the stepping and every output, the callback included) under valgrind's
callgrind, with the granite and the module of the build DIR (valgrind needs a build without
-march=native where the machine has AVX-512: -DGRANITE_NATIVE=OFF). Counts repeat exactly, where
this machine's wall times scatter by 10-30% from run to run.
"""
import argparse
import json
import os
import re
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

CASE = """
name = "python-overhead"
[[material]]
name = "rock"
young = "5e5kgf/cm2"
poisson = 0.2
density = "2650kg/m3"
friction_angle = 25
[law]
name = "hertz-mindlin"
[packing]
kind = "fcc"
cubes = [{n}, {n}, {n}]
radius = "1e-2cm"
overlap = "9.3e-8m"
[integration]
local_damping = 0.05
[[stage]]
name = "shear"
steps = {steps}
velocity_gradient = [[0, 1, 0], [0, 0, 0], [0, 0, 0]]
[output]
interval = 100
vtk = false
progress = false
checkpoint_interval = 0
"""

SCRIPT = """
import sys, granite
rows = []
def on_output(row):
    x = sim.unwrapped_positions  # a view of the engine's records
    rows.append((row["step"], row["q"] / row["p"] if row["p"] > 0 else 0.0, x[0, 0]))
sim = granite.Simulation(granite.Case.from_toml(sys.argv[1]), threads=int(sys.argv[2]), on_output=on_output)
sim.run()
assert len(rows) == {rows}, len(rows)
if granite.rank() == 0:
    print(sim.summary["wall_time_stages"])
"""


def timed(command, env=None):
    """The command's wall time and its standard output."""
    started = time.perf_counter()
    done = subprocess.run(command, check=True, stdout=subprocess.PIPE, text=True, env=env)
    return time.perf_counter() - started, done.stdout


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cubes", type=int, default=20)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ranks", type=int, default=0, help="run both under mpirun -n RANKS (0: one process)")
    parser.add_argument("--granite", default=str(pathlib.Path(__file__).resolve().parents[1] / "build" / "granite"))
    parser.add_argument("--callgrind", metavar="DIR", help="count instructions with this build's granite and module instead")
    o = parser.parse_args()
    if o.callgrind:
        return count_instructions(o)
    with tempfile.TemporaryDirectory() as work:
        case = pathlib.Path(work) / "overhead.toml"
        case.write_text(CASE.format(n=o.cubes, steps=o.steps))
        script = SCRIPT.format(rows=o.steps // 100 + 1)
        cli, python, cli_stages, python_stages = [], [], [], []
        # Open MPI refuses root without these; more ranks than cores need --oversubscribe.
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        launch = ["mpirun", "-n", str(o.ranks), "--oversubscribe", "--bind-to", "none"] if o.ranks > 0 else []
        for k in range(o.repeats):
            seconds, _ = timed(launch + [o.granite, "run", str(case), "--out", f"{work}/cli", "--force", "--threads", str(o.threads)],
                               env=env)
            cli.append(seconds)
            cli_stages.append(json.loads((pathlib.Path(work) / "cli" / "summary.json").read_text())["wall_time_stages"])
            seconds, out = timed(launch + [sys.executable, "-c", script, str(case), str(o.threads)], env=env)
            python.append(seconds)
            python_stages.append(float(out.split()[-1]))
            print(f"round {k + 1}: granite run {cli[-1]:.3f} s (stages {cli_stages[-1]:.3f} s), "
                  f"Python {python[-1]:.3f} s (stages {python_stages[-1]:.3f} s)", flush=True)
    n = 4 * o.cubes ** 3
    c, p = statistics.median(cli), statistics.median(python)
    cs, ps = statistics.median(cli_stages), statistics.median(python_stages)
    print(f"{n} spheres, {o.steps} steps, {max(o.ranks, 1)} rank(s) x {o.threads} thread(s): median granite run {c:.3f} s, Python {p:.3f} s; "
          f"stages {cs:.3f} s and {ps:.3f} s ({n * o.steps / cs:.3g} and {n * o.steps / ps:.3g} particle-steps/s)")
    # The machine's speed drifts over minutes: each round's own ratio, then their median, and the
    # ratio of the best times, say more than the ratio of the medians.
    paired = statistics.median(b / a for a, b in zip(cli, python))
    paired_stages = statistics.median(b / a for a, b in zip(cli_stages, python_stages))
    print(f"per-round ratios: {', '.join(f'{b / a:.3f}' for a, b in zip(cli, python))}; best times: granite run {min(cli):.3f} s, "
          f"Python {min(python):.3f} s (ratio {min(python) / min(cli):.4f})")
    print(f"stages ratio: {paired_stages:.4f} (median of the rounds'; of the medians {ps / cs:.4f})")
    print(f"ratio: {paired:.4f}")


def count_instructions(o):
    build = pathlib.Path(o.callgrind).resolve()
    with tempfile.TemporaryDirectory() as work:
        case = pathlib.Path(work) / "overhead.toml"
        case.write_text(CASE.format(n=o.cubes, steps=o.steps))
        script = pathlib.Path(work) / "driver.py"
        script.write_text(SCRIPT.format(rows=o.steps // 100 + 1))
        env = dict(os.environ, PYTHONPATH=str(build / "python"))
        counts = {}
        for name, command in (("granite run", [str(build / "granite"), "run", str(case), "--out", f"{work}/cli", "--threads", "1"]),
                              ("Python", [sys.executable, str(script), str(case), "1"])):
            out = pathlib.Path(work) / f"{name.split()[0]}.callgrind"
            done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                                   "--toggle-collect=granite::engine::run_stages*", *command],
                                  capture_output=True, text=True, env=env)
            if done.returncode != 0:
                raise SystemExit(f"{name} under callgrind failed:\n{done.stderr[-2000:]}")
            counts[name] = int(re.search(r"Collected : (\d+)", done.stderr).group(1))
            print(f"{name}: {counts[name]:,} instructions in the runner", flush=True)
    n = 4 * o.cubes ** 3
    print(f"{n} spheres, {o.steps} steps, 1 thread: {counts['granite run'] / (n * o.steps):.1f} instructions per particle-step")
    print(f"instructions ratio: {counts['Python'] / counts['granite run']:.5f}")


if __name__ == "__main__":
    main()

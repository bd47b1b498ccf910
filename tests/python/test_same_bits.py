"""A case run from Python gives the bits `granite run` gives: the same history.csv and state.bin,
byte for byte, for 1 and 2 threads, whether it runs whole, stage by stage or in steps; and the
in-memory history holds the values history.csv prints."""
import csv
import json

import granite
import pytest

from conftest import example, granite_cli


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    granite_cli("run", example("triaxial-random.toml"), "--out", out, "--threads", 2)
    return out


def read(path):
    return path.read_bytes()


@pytest.mark.parametrize("threads", [1, 2])
def test_whole_run_gives_the_cli_files(tmp_path, cli_run, threads):
    case = granite.Case.from_toml(example("triaxial-random.toml"))
    sim = granite.Simulation(case, threads=threads, out=tmp_path / "py")
    sim.run()
    for name in ["history.csv", "state.bin"]:
        assert read(tmp_path / "py" / name) == read(cli_run / name), name
    # summary.json: the same but for the clocks
    timed = ("wall_time", "particle_steps_per_second")
    def untimed(j):
        if isinstance(j, dict):
            return {k: untimed(v) for k, v in j.items() if not k.startswith(timed)}
        return [untimed(v) for v in j] if isinstance(j, list) else j
    summary = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert untimed(summary) == untimed(json.loads((cli_run / "summary.json").read_text()))
    assert untimed(sim.summary) == untimed(summary)
    assert [s["ended_by"] for s in sim.stages] == ["stress_reached", "strain"]


def test_run_in_pieces_gives_the_same_bits(tmp_path, cli_run):
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")), out=tmp_path / "py")
    sim.step(357)           # inside the first stage
    sim.run_stage("isotropic")
    assert sim.stage == "shear"
    sim.step(1)
    sim.step(4000)
    sim.run()
    assert sim.finished
    assert read(tmp_path / "py" / "history.csv") == read(cli_run / "history.csv")
    assert read(tmp_path / "py" / "state.bin") == read(cli_run / "state.bin")


def test_history_holds_what_history_csv_prints(cli_run):
    sim = granite.Simulation(granite.Case.from_toml(example("triaxial-random.toml")))
    sim.run()
    history = sim.history
    with open(cli_run / "history.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(history["step"]) > 10
    assert list(rows[0].keys()) == list(history.keys())
    for k, row in enumerate(rows):
        assert row["stage"] == history["stage"][k]
        for column, text in row.items():
            if column == "stage":
                continue
            value = history[column][k]
            if history[column].dtype.kind == "i":
                assert int(text) == value, column
            else:  # as history.csv prints it: 10 significant digits (6 for the error measures)
                assert text in (f"{value:.10g}", f"{value:.6g}"), (column, text, value)

"""granite.study.paper and granite.study.cyclic return the summaries `granite study` writes."""
import json

import granite

from conftest import granite_cli

TIMED = ("wall_time", "wall_seconds", "particle_steps_per_second")


def untimed(j):
    if isinstance(j, dict):
        return {k: untimed(v) for k, v in j.items() if not k.startswith(TIMED)}
    return [untimed(v) for v in j] if isinstance(j, list) else j


def test_paper_study_returns_its_summary(tmp_path):
    granite_cli("study", "paper", "--no-free", "--out", tmp_path / "cli")
    summary = granite.study.paper(free_runs=False, out=tmp_path / "py")
    assert untimed(summary) == untimed(json.loads((tmp_path / "cli" / "summary.json").read_text()))
    assert (tmp_path / "py" / "comparison.csv").read_bytes() == (tmp_path / "cli" / "comparison.csv").read_bytes()
    assert not (tmp_path / "py" / "comparison.png").exists()  # the plots are the command's


def test_cyclic_study_returns_its_summary(tmp_path):
    granite_cli("study", "cyclic", "--amplitudes", "1e-5", "1e-4", "--out", tmp_path / "cli")
    summary = granite.study.cyclic(amplitudes=[1e-5, 1e-4])
    assert untimed(summary) == untimed(json.loads((tmp_path / "cli" / "summary.json").read_text()))
    try:
        granite.study.cyclic(amplitudes=[1e-3, 1e-5])
        raise AssertionError("decreasing amplitudes accepted")
    except granite.InputError as e:
        assert "increasing strain amplitudes" in str(e)

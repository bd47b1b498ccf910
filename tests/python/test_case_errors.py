"""Bad input through Python raises CaseError (a ValueError) with the message `granite run`
prints: every file of the malformed corpus, its line included; a value set from Python is named
by its key alone; a numerical fault raises NumericalFault with the run's diagnosis."""
import granite
import pytest

from conftest import SOURCE, example, granite_cli

CORPUS = sorted((SOURCE / "tests" / "data" / "malformed").glob("*.toml"))


def cli_message(path, tmp_path):
    done = granite_cli("run", path, "--out", tmp_path / "cli", check=False)
    assert done.returncode == 2, (path.name, done.stderr)
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("granite: ")
    return last[len("granite: "):]


def test_the_corpus_is_large():
    assert len(CORPUS) >= 140


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_each_malformed_case_raises_the_cli_message(path, tmp_path):
    expected = cli_message(path, tmp_path)
    with pytest.raises(granite.InputError) as raised:
        granite.Simulation(granite.Case.from_toml(path), out=tmp_path / "py")
    assert str(raised.value) == expected
    assert isinstance(raised.value, ValueError)
    if f"{path}:" in expected and not "syntax error" in expected:
        assert isinstance(raised.value, granite.CaseError)
    assert not (tmp_path / "py").exists()  # refused before anything is written


def test_a_value_set_from_python_is_named_by_its_key(tmp_path):
    case = granite.Case.from_toml(example("triaxial-random.toml"))
    case["law"]["restitution"] = 1.5
    with pytest.raises(granite.CaseError) as raised:
        case.validate()
    assert str(raised.value) == (f"{example('triaxial-random.toml')}: key 'law.restitution': expected a number in [0, 1], got 1.5")
    # an edit elsewhere leaves the file's own values their lines
    bad = SOURCE / "tests" / "data" / "malformed" / "65-number-nan.toml"
    case = granite.Case.from_toml(bad)
    case["output"] = {"interval": 50}
    with pytest.raises(granite.CaseError) as raised:
        case.validate()
    assert str(raised.value) == f"{bad}:7: key 'material[0].young': expected a finite number, got nan"


def test_a_dict_case_is_checked_as_a_file_is():
    case = granite.Case({"material": [{"name": "rock", "young": "5e5kgf/cm2", "poisson": 0.2, "density": 2650, "friction": 0.5}],
                         "law": {"name": "hertz-mindlin"},
                         "particle": [{"position": [0, 0, 0], "radius": "0.1mm"}],
                         "stage": [{"name": "s", "steps": -3}]})
    with pytest.raises(granite.CaseError) as raised:
        case.validate()
    assert str(raised.value).startswith("case: key 'stage[0].steps': expected an integer")
    case["stage"][0]["steps"] = 10
    assert case.validate() == []
    case["stage"][0]["steps"] = None
    with pytest.raises(granite.CaseError, match=r"key 'stage\[0\].steps': None is no TOML value"):
        case.validate()


def test_a_numerical_fault_raises_numerical_fault_with_the_diagnosis(tmp_path):
    # The random triaxial example at 10 x its critical time step, allowed: the leapfrog creates
    # energy and the run stops on the energy balance.
    case = granite.Case.from_toml(example("triaxial-random.toml"))
    case["integration"]["time_step"] = "9.958e-07s"
    case["integration"]["allow_unstable_time_step"] = True
    case.write(tmp_path / "unstable.toml")
    done = granite_cli("run", tmp_path / "unstable.toml", "--out", tmp_path / "cli", check=False)
    assert done.returncode == 3
    diagnosis = done.stderr.split("numerical fault: ")[1].split(". The last good checkpoint")[0].split(". No checkpoint")[0]
    with pytest.warns(UserWarning, match="time step"):
        sim = granite.Simulation(case)
    with pytest.raises(granite.NumericalFault) as raised:
        sim.run()
    assert isinstance(raised.value, RuntimeError)
    assert str(raised.value) == diagnosis
    assert "energy created from nothing" in str(raised.value)

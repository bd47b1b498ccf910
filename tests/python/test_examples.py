"""The Python examples (examples/python) run as a user runs them, and give what they say."""
import re
import subprocess
import sys

from conftest import SOURCE


def run(name, out):
    done = subprocess.run([sys.executable, str(SOURCE / "examples" / "python" / name), "--out", str(out)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_friction_sweep_orders_the_strength_by_friction(tmp_path):
    out = run("friction_sweep.py", tmp_path)
    peaks = [float(p) for p in re.findall(r"peak q/p = ([0-9.]+)", out)]
    assert len(peaks) == 3
    assert peaks[0] < peaks[1] < peaks[2]
    assert 0.3 < peaks[1] < 1.0  # 25 degrees on a dense random packing at constant p
    assert (tmp_path / "friction_sweep.png").stat().st_size > 10000


def test_custom_path_stops_the_shear_past_its_peak(tmp_path):
    out = run("custom_path.py", tmp_path)
    assert re.search(r"stage shear: \d+ steps, ended by observer", out)
    assert re.search(r"stage unload: \d+ steps, ended by stress_reached", out)
    assert re.search(r"stage reload: \d+ steps, ended by stress_reached", out)
    rows = (tmp_path / "custom_path.csv").read_text().splitlines()
    assert rows[0] == "stage,step,strain_xx,volumetric_strain,p,q"
    table = [(r.split(",")[0], *map(float, r.split(",")[1:])) for r in rows[1:]]
    ratio = [q / p for stage, _, _, _, p, q in table if stage == "shear" and p > 0]
    peak = max(ratio)
    # the stage ended at the first output 5% below the peak (its closing row, one step on, follows)
    assert ratio[-2] < 0.95 * peak and all(r >= 0.95 * max(ratio[:k + 1]) for k, r in enumerate(ratio[:-2]))
    assert ratio.index(peak) < len(ratio) - 2
    kgf_cm2 = 98066.5
    unload = [p for stage, _, _, _, p, _ in table if stage == "unload"]
    assert abs(unload[-1] / (2 * kgf_cm2) - 1) < 2e-3 and abs(table[-1][4] / (5 * kgf_cm2) - 1) < 2e-3


def test_force_chains_writes_every_contact_to_vtk(tmp_path):
    out = run("force_chains.py", tmp_path)
    contacts = int(re.search(r"(\d+) contacts at axial strain", out).group(1))
    assert contacts > 3000  # 864 spheres, about 12 contacts each past the peak
    import vtk
    reader = vtk.vtkPolyDataReader()
    reader.SetFileName(str(tmp_path / "force_chains.vtk"))
    reader.Update()
    data = reader.GetOutput()
    assert data.GetNumberOfLines() == contacts
    forces = data.GetCellData().GetArray("normal_force")
    assert forces.GetNumberOfTuples() == contacts and forces.GetRange()[0] > 0
    assert (tmp_path / "force_chains.png").stat().st_size > 10000

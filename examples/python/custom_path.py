#!/usr/bin/env python3
"""A loading programme with a stop criterion of one's own.

The random packing of examples/triaxial-random.toml is consolidated to 5 kgf/cm2, then sheared at
constant p and Lode parameter until it starts to dilate: the on_output callback watches the
volumetric strain (compression positive) and ends the stage once it has fallen 1e-5 below its
largest value. The script then adds two stages of its own, an isotropic unloading to 2 kgf/cm2
and a reloading to 5 kgf/cm2, and runs them. It prints where each stage ended and writes the
history as CSV (custom_path.csv).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/custom_path.py [--out DIR]
"""
import argparse
import csv
import pathlib

import granite

HERE = pathlib.Path(__file__).resolve().parent


class DilationOnset:
    """Ends the shear stage once the volumetric strain has turned: the packing dilates."""

    def __init__(self, drop=1e-5):
        self.drop = drop
        self.largest = None
        self.at = None

    def __call__(self, row):
        if row["stage"] != "shear":
            return False
        v = row["volumetric_strain"]
        self.largest = v if self.largest is None else max(self.largest, v)
        if v < self.largest - self.drop:
            self.at = row
            return True
        return False


def isotropic(name, stress):
    return {"name": name, "stress_reached": True, "steps": 400000,
            "control": {"kind": "isotropic", "mean_stress": stress, "max_strain_rate": 50, "stress_tolerance": 1e-3}}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/custom-path", help="where the history goes")
    out = pathlib.Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)

    case = granite.Case.from_toml(HERE.parent / "triaxial-random.toml")
    case["stage"][1]["strain"]["value"] = 0.03  # a bound: the criterion ends the shear first
    onset = DilationOnset()
    sim = granite.Simulation(case, on_output=onset)
    sim.run_stage("isotropic")
    sim.run_stage("shear")
    if onset.at is None:
        raise SystemExit("the packing did not dilate before 3% axial strain")
    print(f"dilation from axial strain {onset.at['strain_xx']:.5f}: q/p = {onset.at['q'] / onset.at['p']:.3f}, "
          f"volumetric strain {onset.at['volumetric_strain']:.6f} (largest {onset.largest:.6f})")

    sim.case["stage"].append(isotropic("unload", "2kgf/cm2"))
    sim.case["stage"].append(isotropic("reload", "5kgf/cm2"))
    sim.run()
    for stage in sim.stages:
        print(f"stage {stage['name']}: {stage['steps']} steps, ended by {stage['ended_by']}")

    h = sim.history
    with open(out / "custom_path.csv", "w", newline="") as f:
        writer = csv.writer(f)
        columns = ["stage", "step", "strain_xx", "volumetric_strain", "p", "q"]
        writer.writerow(columns)
        writer.writerows(zip(*(h[c] for c in columns)))
    print(f"history: {out / 'custom_path.csv'}")


if __name__ == "__main__":
    main()

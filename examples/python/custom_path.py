#!/usr/bin/env python3
"""A loading programme with a stop criterion of one's own.

The random packing of examples/triaxial-random.toml is consolidated to 5 kgf/cm2, then sheared at
constant p and Lode parameter past its peak strength: the on_output callback watches the stress
ratio q/p and ends the stage once it has softened 5% below the largest value seen. The script then
adds two stages of its own, an isotropic unloading to 2 kgf/cm2 and a reloading to 5 kgf/cm2, and
runs them. It prints where each stage ended and writes the history as CSV (custom_path.csv).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/custom_path.py [--out DIR]
"""
import argparse
import csv
import pathlib

import granite

HERE = pathlib.Path(__file__).resolve().parent


class PastThePeak:
    """Ends the shear stage once q/p has fallen a fraction `softening` below its largest value."""

    def __init__(self, softening=0.05):
        self.softening = softening
        self.peak = None  # the row of the largest q/p so far
        self.at = None    # the row that ended the stage

    def __call__(self, row):
        if row["stage"] != "shear" or row["p"] <= 0:
            return False
        ratio = row["q"] / row["p"]
        if self.peak is None or ratio > self.peak["q"] / self.peak["p"]:
            self.peak = row
        if ratio < (1 - self.softening) * self.peak["q"] / self.peak["p"]:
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
    criterion = PastThePeak()
    sim = granite.Simulation(case, on_output=criterion)
    sim.run_stage("isotropic")
    sim.run_stage("shear")
    if criterion.at is None:
        raise SystemExit("no softening past the peak within 3% axial strain")
    peak, end = criterion.peak, criterion.at
    print(f"peak q/p = {peak['q'] / peak['p']:.3f} at axial strain {peak['strain_xx']:.5f}; "
          f"stopped at q/p = {end['q'] / end['p']:.3f}, axial strain {end['strain_xx']:.5f}")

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

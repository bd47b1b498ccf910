#!/usr/bin/env python3
"""Three friction angles on one random packing: prepared once, sheared three times.

The random triaxial example (examples/triaxial-random.toml: 300 rock spheres grown to 5 kgf/cm2)
is consolidated once and saved; each member of the sweep loads that state, sets the rock's
friction angle and shears it at constant p and Lode parameter. One plot, q/p against the axial
strain for each friction angle (friction_sweep.png), and the peak of each on stdout.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/friction_sweep.py [--out DIR]
"""
import argparse
import pathlib

import granite

HERE = pathlib.Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/friction-sweep", help="where the state and the plot go")
    out = pathlib.Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)

    case = granite.Case.from_toml(HERE.parent / "triaxial-random.toml")
    case["stage"][1]["strain"]["value"] = 0.005  # shear to 0.5% axial strain
    prepared = granite.Simulation(case)
    prepared.run_stage("isotropic")
    prepared.save(out / "consolidated.bin")

    curves = {}
    for angle in (15, 25, 35):  # degrees
        sim = granite.Simulation.load(out / "consolidated.bin")
        sim.case["material"][0]["friction_angle"] = angle
        sim.run()
        h = sim.history
        shear = [k for k, stage in enumerate(h["stage"]) if stage == "shear"]
        curves[angle] = (h["strain_xx"][shear], h["q"][shear] / h["p"][shear])
        print(f"friction angle {angle} deg: peak q/p = {curves[angle][1].max():.3f}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(figsize=(6, 4))
    for angle, (strain, ratio) in curves.items():
        axes.plot(100 * strain, ratio, label=f"$\\phi_\\mu$ = {angle}°")
    axes.set_xlabel("axial strain $\\varepsilon_{xx}$ (%)")
    axes.set_ylabel("q / p")
    axes.set_title("300 rock spheres, p = 5 kgf/cm², Lode parameter -0.5")
    axes.legend()
    figure.tight_layout()
    figure.savefig(out / "friction_sweep.png", dpi=120)
    print(f"plot: {out / 'friction_sweep.png'}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The force chains of the sheared FCC array.

The free FCC array of examples/fcc-lode-shear.toml, 6 x 6 x 6 cubes (864 spheres), sheared at
constant p and Lode parameter to 0.3% axial strain, past its peak, where sliding contacts break
the lattice's symmetry. Its contacts at the end: a plot of the chains in a slab of the cell seen
along z, each contact a line from centre to centre whose width follows its normal force
(force_chains.png), and all of them as a VTK file of lines with their forces (force_chains.vtk,
which ParaView reads).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/force_chains.py [--out DIR]
"""
import argparse
import pathlib

import numpy as np

import granite

HERE = pathlib.Path(__file__).resolve().parent


def write_vtk(path, sim, contacts):
    """Legacy VTK polydata: one line per contact from i's wrapped centre along its branch."""
    x = sim.positions
    row = np.empty(len(sim.ids), dtype=int)
    row[sim.ids] = np.arange(len(sim.ids))
    start = x[row[contacts["i"]]]
    end = start + contacts["branch"]
    n = len(start)
    normal = np.linalg.norm(contacts["normal_force"], axis=1)
    tangential = np.linalg.norm(contacts["tangential_force"], axis=1)
    with open(path, "w") as f:
        f.write("# vtk DataFile Version 3.0\ngranite contacts\nASCII\nDATASET POLYDATA\n")
        f.write(f"POINTS {2 * n} double\n")
        for a, b in zip(start, end):
            f.write(f"{a[0]:.9g} {a[1]:.9g} {a[2]:.9g}\n{b[0]:.9g} {b[1]:.9g} {b[2]:.9g}\n")
        f.write(f"LINES {n} {3 * n}\n")
        for k in range(n):
            f.write(f"2 {2 * k} {2 * k + 1}\n")
        f.write(f"CELL_DATA {n}\nSCALARS normal_force double 1\nLOOKUP_TABLE default\n")
        f.write("\n".join(f"{v:.9g}" for v in normal) + "\n")
        f.write("SCALARS tangential_force double 1\nLOOKUP_TABLE default\n")
        f.write("\n".join(f"{v:.9g}" for v in tangential) + "\n")
        f.write("SCALARS sliding int 1\nLOOKUP_TABLE default\n")
        f.write("\n".join(str(int(s)) for s in contacts["sliding"]) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/force-chains", help="where the plot and the VTK file go")
    out = pathlib.Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)

    case = granite.Case.from_toml(HERE.parent / "fcc-lode-shear.toml")
    case["packing"]["cubes"] = [6, 6, 6]
    case["stage"][1]["strain"]["value"] = 0.003
    sim = granite.Simulation(case)
    sim.run()
    contacts = sim.contacts
    normal = np.linalg.norm(contacts["normal_force"], axis=1)
    print(f"{len(normal)} contacts at axial strain {sim.history['strain_xx'][-1]:.4f}, q/p = {sim.q / sim.p:.3f}: "
          f"normal force mean {normal.mean():.4g} N, max/mean {normal.max() / normal.mean():.2f}, "
          f"{contacts['sliding'].mean():.1%} sliding")

    write_vtk(out / "force_chains.vtk", sim, contacts)
    print(f"VTK: {out / 'force_chains.vtk'}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    x = sim.positions
    row = np.empty(len(sim.ids), dtype=int)
    row[sim.ids] = np.arange(len(sim.ids))
    start = x[row[contacts["i"]]]
    end = start + contacts["branch"]
    height = sim.cell[2, 2]
    slab = np.abs(0.5 * (start[:, 2] + end[:, 2]) - 0.5 * height) < 0.25 * height  # the middle half along z
    lines = LineCollection(np.stack([start[slab, :2], end[slab, :2]], axis=1) * 1e3,
                           linewidths=3.0 * normal[slab] / normal.max(), colors="k")
    figure, axes = plt.subplots(figsize=(5, 5))
    axes.add_collection(lines)
    axes.autoscale()
    axes.set_aspect("equal")
    axes.set_xlabel("x (mm)")
    axes.set_ylabel("y (mm)")
    axes.set_title("normal contact forces, FCC array past its peak")
    figure.tight_layout()
    figure.savefig(out / "force_chains.png", dpi=120)
    print(f"plot: {out / 'force_chains.png'}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Draws degradation.png and loops.png for `granite study cyclic`: E_eq/E_0 and the damping ratio h
against the strain amplitude (log axis, one line per law, Mindlin-Deresiewicz dotted as in the
paper's figures, its Hardin-Drnevich fit dashed), and the reported loops (q against the axial
strain) of Mindlin-Deresiewicz and linear-kt0.7 at two amplitudes. Usage: plot_cyclic.py STUDY_DIR."""
import csv
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def style(name):
    if name == "mindlin-deresiewicz":
        return dict(linestyle=":", linewidth=2.6, color="black", marker="o", zorder=10)
    return dict(linewidth=1.3, marker=".")


def degradation(study, summary):
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    for name, run in summary["runs"].items():
        axes[0].plot(run["amplitudes"], run["E_ratio"], label=name, **style(name))
        axes[1].plot(run["amplitudes"], run["h"], label=name, **style(name))
    fit = summary["hardin_drnevich"]
    md = summary["runs"]["mindlin-deresiewicz"]
    eps = md["amplitudes"]
    ratio = [1.0 / (1.0 + e / fit["eps_r"]) for e in eps] if fit["eps_r"] > 0 else []
    if ratio:
        label = f"Hardin-Drnevich, eps_r = {fit['eps_r']:.3g}"
        axes[0].plot(eps, ratio, linestyle="--", color="grey", label=label)
        axes[1].plot(eps, [fit["h_max"] * (1.0 - r) for r in ratio], linestyle="--", color="grey",
                     label=f"h_max (1 - E/E_0), h_max = {fit['h_max']:.3g}")
    for ax, label in zip(axes, ["E_eq / E_0", "damping ratio h"]):
        ax.set_xscale("log")
        ax.set_xlabel("axial strain amplitude eps_a")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"modulus degradation ({summary['packing']}, {summary['kinematics']})")
    axes[1].set_title("damping")
    fig.tight_layout()
    fig.savefig(study / "degradation.png", dpi=110)


def loops(study, summary):
    amplitudes = summary["runs"]["mindlin-deresiewicz"]["amplitudes"]
    chosen = [a for a in amplitudes if abs(a - 1e-4) < 1e-12 or abs(a - 1e-3) < 1e-12] or amplitudes[-2:]
    fig, axes = plt.subplots(1, len(chosen), figsize=(6.5 * len(chosen), 5), squeeze=False)
    for ax, amplitude in zip(axes[0], chosen):
        for name in ("mindlin-deresiewicz", "linear-kt0.7"):
            path = study / "loops" / f"{name}_{amplitude:.0e}.csv".replace("e-0", "e-0")
            if not path.exists():
                continue
            rows = list(csv.DictReader(open(path)))
            ax.plot([100 * float(r["strain"]) for r in rows], [float(r["q_Pa"]) / 1e3 for r in rows], label=name,
                    **{k: v for k, v in style(name).items() if k != "marker"})
        ax.set_title(f"the reported cycle at eps_a = {amplitude:.0e}")
        ax.set_xlabel("axial strain (%)")
        ax.set_ylabel("q (kPa)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(study / "loops.png", dpi=110)


def main():
    study = pathlib.Path(sys.argv[1])
    summary = json.load(open(study / "summary.json"))
    degradation(study, summary)
    loops(study, summary)


if __name__ == "__main__":
    main()

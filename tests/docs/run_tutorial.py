"""Runs docs/tutorial.md as a reader would: writes each ```LANG file=NAME block to NAME, runs each
line of each ```sh block (comments skipped) in a fresh folder with the granite executable first on
PATH, in order, and fails on the first command that fails. Then checks the physics the tutorial
states: the servoed stresses held, the peak stress ratio and the dilation of the triaxial test,
a peak friction angle that grows with the grains' friction across the sweep, and the cyclic loop's
modulus and damping ratio, each within the range the text quotes.

usage: run_tutorial.py GRANITE TUTORIAL.md WORK_DIR
"""
import csv
import os
import re
import shutil
import subprocess
import sys


def fail(message):
    print(f"FAIL: {message}")
    sys.exit(1)


def check_range(what, value, low, high):
    print(f"{what} = {value:.4g} (expected in [{low}, {high}])")
    if not low <= value <= high:
        fail(f"{what} = {value:.4g} is outside [{low}, {high}]")


def main():
    granite, tutorial, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    env = dict(os.environ, PATH=os.path.dirname(os.path.abspath(granite)) + os.pathsep + os.environ.get("PATH", ""),
               MPLBACKEND="Agg")
    text = open(tutorial, encoding="utf-8").read()
    printed = ""
    for language, name, body in re.findall(r"^```(\w+)(?: file=(\S+))?\n(.*?)^```", text, re.S | re.M):
        if name:
            with open(os.path.join(work, name), "w", encoding="utf-8") as f:
                f.write(body)
        elif language == "sh":
            for line in body.splitlines():
                command = line.split("#", 1)[0].strip()
                if not command:
                    continue
                print(f"$ {command}", flush=True)
                run = subprocess.run(["bash", "-c", command], cwd=work, env=env, capture_output=True, text=True)
                print(run.stdout, end="")
                printed += run.stdout
                if run.returncode != 0:
                    print(run.stderr)
                    fail(f"'{command}' exited with {run.returncode}")
        else:
            fail(f"a ```{language} block without file=: the tutorial's blocks are files or sh commands")

    def history(folder):
        return list(csv.DictReader(open(os.path.join(work, folder, "history.csv"))))

    if not os.path.isfile(os.path.join(work, "results/prepare/state.bin")):
        fail("the prepared packing wrote no state.bin")
    triaxial = history("results/triaxial")
    for column in ("stress_yy", "stress_zz"):  # held by the servo within 2% once it has caught on
        check_range(f"largest {column} (Pa)", max(float(r[column]) for r in triaxial[5:]), 0.97e5, 1.02e5)
        check_range(f"smallest {column} (Pa)", min(float(r[column]) for r in triaxial[5:]), 0.98e5, 1.03e5)
    peak = float(re.search(r"peak q/p = ([0-9.]+)", printed).group(1))
    check_range("triaxial peak q/p", peak, 0.8, 1.0)
    check_range("triaxial final volumetric strain", float(triaxial[-1]["volumetric_strain"]), -0.02, -0.001)

    angles = [(float(g), float(a)) for g, a in re.findall(r"grains ([0-9.]+) deg: peak ([0-9.]+) deg", printed)]
    if [g for g, _ in angles] != [10.0, 25.0, 40.0]:
        fail(f"the sweep's members are {angles}, expected friction angles 10, 25, 40")
    if not angles[0][1] < angles[1][1] < angles[2][1]:
        fail(f"the peak friction angle does not grow with the grains' friction: {angles}")
    check_range("peak angle at 10 deg (deg)", angles[0][1], 11, 17)
    check_range("peak angle at 40 deg (deg)", angles[2][1], 24, 30)

    cyclic = re.search(r"secant modulus ([0-9.]+) MPa, damping ratio ([0-9.]+)", printed)
    check_range("cyclic secant modulus (MPa)", float(cyclic.group(1)), 120, 200)
    check_range("cyclic damping ratio", float(cyclic.group(2)), 0.1, 0.22)

    for plot in ("triaxial.png", "friction.png", "cyclic.png"):
        with open(os.path.join(work, plot), "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(f"{plot} is not a PNG")
    print("tutorial: every command ran and every quoted number holds")


main()

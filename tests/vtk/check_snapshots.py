"""Runs small cases with VTK output and reads every snapshot back with VTK's own readers.

Usage: check_snapshots.py GRANITE WORKDIR CASE...

Checks that each snapshot of vtk/snapshots.pvd is a multiblock .vtm of the particles, the
contacts and the periodic cell (when the case has one), that each dataset holds exactly its arrays (name, components,
tuples) as vtkXMLMultiBlockDataReader and the per-dataset readers see them, that the cell is one
hexahedron spanned by H, and that the values agree with the snapshot's contacts table and with
particles.csv where they overlap. Exits non-zero with a message on the first failure.
"""
import csv
import math
import pathlib
import shutil
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET

try:
    from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet, VTK_HEXAHEDRON, VTK_LINE, VTK_VERTEX
    from vtkmodules.vtkIOXML import vtkXMLMultiBlockDataReader, vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader
except ImportError as error:
    sys.exit(f"FAIL: cannot import VTK's Python modules ({error}): install python3-vtk9 (scripts/install-deps.sh)")

PARTICLE_ARRAYS = {"id": 1, "radius": 1, "velocity": 3, "angular_velocity": 3, "force": 3, "material": 1}
CONTACT_ARRAYS = {"id_i": 1, "id_j": 1, "wall": 1, "force": 3, "normal_force": 1, "tangential_force": 3, "normal": 3,
                  "branch": 3, "sliding": 1}
CELL_ARRAYS = {"volume": 1, "edges": 9}
CSV_COLUMNS = ["id_i", "id_j", "wall", "branch_x", "branch_y", "branch_z", "normal_force_x", "normal_force_y",
               "normal_force_z", "tangential_force_x", "tangential_force_y", "tangential_force_z", "normal_force",
               "sliding"]
RADIUS = 1e-4  # every sphere of the cases


def length(value):
    """A case file's length: a number (m) or a string in mm or m."""
    if isinstance(value, str):
        for unit, scale in (("mm", 1e-3), ("m", 1.0)):
            if value.endswith(unit):
                return float(value.removesuffix(unit)) * scale
    return float(value)


def check(condition, message):
    if not condition:
        sys.exit(f"FAIL: {message}")


def close(a, b, scale, tolerance=1e-9):
    return all(abs(x - y) <= tolerance * scale for x, y in zip(a, b))


def arrays(data, expected, tuples, where):
    """Every array of `data` (point or cell data): exactly the expected names, components, tuples."""
    names = {data.GetArrayName(k) for k in range(data.GetNumberOfArrays())}
    check(names == set(expected), f"{where}: arrays {sorted(names)}, expected {sorted(expected)}")
    out = {}
    for name, components in expected.items():
        a = data.GetArray(name)
        check(a.GetNumberOfComponents() == components,
              f"{where}: {name} has {a.GetNumberOfComponents()} components, expected {components}")
        check(a.GetNumberOfTuples() == tuples, f"{where}: {name} has {a.GetNumberOfTuples()} tuples, expected {tuples}")
        out[name] = [a.GetTuple(k) for k in range(tuples)]
    return out


def read(reader_class, path):
    reader = reader_class()
    reader.SetFileName(str(path))
    reader.Update()
    check(reader.GetErrorCode() == 0, f"{path}: the reader reports an error")
    return reader.GetOutput()


def check_particles(data, where, count):
    check(data.GetNumberOfPoints() == count, f"{where}: {data.GetNumberOfPoints()} points, expected {count}")
    check(data.GetNumberOfVerts() == count and data.GetNumberOfLines() == 0, f"{where}: one vertex per particle")
    check(data.GetCellData().GetNumberOfArrays() == 0, f"{where}: particles carry no cell data")
    values = arrays(data.GetPointData(), PARTICLE_ARRAYS, count, where)
    values["position"] = [data.GetPoint(k) for k in range(count)]
    check(all(r == (RADIUS,) for r in values["radius"]), f"{where}: radius {values['radius']}")
    return values


def check_contacts(data, where):
    c = data.GetNumberOfCells()
    check(data.GetNumberOfLines() == c and data.GetNumberOfPoints() == 2 * c, f"{where}: one line of two points per contact")
    check(data.GetPointData().GetNumberOfArrays() == 0, f"{where}: contact end points carry no point data")
    check(all(data.GetCellType(k) == VTK_LINE for k in range(c)), f"{where}: contacts are lines")
    values = arrays(data.GetCellData(), CONTACT_ARRAYS, c, where)
    values["ends"] = [(data.GetPoint(2 * k), data.GetPoint(2 * k + 1)) for k in range(c)]
    return values


def check_cell(data, where, H):
    check(data.GetNumberOfPoints() == 8 and data.GetNumberOfCells() == 1, f"{where}: one cell of 8 points")
    check(data.GetCellType(0) == VTK_HEXAHEDRON, f"{where}: cell type {data.GetCellType(0)}, expected VTK_HEXAHEDRON")
    values = arrays(data.GetCellData(), CELL_ARRAYS, 1, where)
    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    for k, s in enumerate(corners):
        expected = [sum(H[i][j] * s[j] for j in range(3)) for i in range(3)]
        check(close(data.GetPoint(k), expected, 2e-3, 1e-12), f"{where}: corner {k} at {data.GetPoint(k)}, expected {expected}")
    check(close(values["edges"][0], [H[i][j] for i in range(3) for j in range(3)], 2e-3, 1e-12), f"{where}: edges")
    volume = H[0][0] * H[1][1] * H[2][2]  # the cases' H are upper triangular
    check(close(values["volume"][0], [volume], volume, 1e-12), f"{where}: volume {values['volume'][0]}")


def compare_table(contacts, table, where):
    check(len(table) == len(contacts["id_i"]), f"{where}: {len(table)} rows, {len(contacts['id_i'])} contacts")
    for k, row in enumerate(table):
        f = contacts["force"][k]
        scale = max(1e-9, max(abs(x) for x in f))
        fn = [float(row[f"normal_force_{a}"]) for a in "xyz"]
        ft = [float(row[f"tangential_force_{a}"]) for a in "xyz"]
        branch = [float(row[f"branch_{a}"]) for a in "xyz"]
        check(int(row["id_i"]) == contacts["id_i"][k][0] and int(row["id_j"]) == contacts["id_j"][k][0]
              and int(row["wall"]) == contacts["wall"][k][0], f"{where} row {k}: ids")
        check(int(row["sliding"]) == contacts["sliding"][k][0], f"{where} row {k}: sliding")
        check(list(contacts["branch"][k]) == branch, f"{where} row {k}: branch")
        check(list(contacts["tangential_force"][k]) == ft, f"{where} row {k}: tangential force")
        check(float(row["normal_force"]) == contacts["normal_force"][k][0], f"{where} row {k}: normal force")
        check(close([a + b for a, b in zip(fn, ft)], f, scale, 1e-12), f"{where} row {k}: normal + tangential = force")
        n = contacts["normal"][k]
        length = math.sqrt(sum(x * x for x in branch))
        check(close(n, [x / length for x in branch], 1.0, 1e-12), f"{where} row {k}: normal along the branch")
        check(close(fn, [x * float(row["normal_force"]) for x in n], scale, 1e-12), f"{where} row {k}: normal force vector")
        start, end = contacts["ends"][k]
        check(close([b - a for a, b in zip(start, end)], branch, RADIUS, 1e-9), f"{where} row {k}: the line is the branch")


def check_case(granite, case, work):
    """One case's run and every snapshot of it; returns the kinds of contact seen."""
    setup = tomllib.loads(case.read_text())
    edges = setup.get("cell", {}).get("edges")  # rows: the edge vectors a, b, c
    H = [[length(edges[j][i]) for j in range(3)] for i in range(3)] if edges else None
    out = work / setup["name"]
    run = subprocess.run([granite, "run", str(case), "--out", str(out)], capture_output=True, text=True)
    check(run.returncode == 0, f"granite run {case} exited {run.returncode}: {run.stderr}")

    tracked = {}  # (step, id) -> particles.csv row
    with open(out / "particles.csv", newline="") as f:
        for row in csv.DictReader(f):
            tracked[(int(row["step"]), int(row["id"]))] = row
    count = len(setup["particle"])
    blocks_expected = ["particles", "contacts"] + (["cell"] if H else [])

    collection = ET.parse(out / "vtk" / "snapshots.pvd").getroot().find("Collection")
    entries = [(float(d.get("timestep")), d.get("file")) for d in collection.findall("DataSet")]
    check(len(entries) >= 3, f"{case}: snapshots.pvd lists {len(entries)} snapshots")
    seen = {"wall": 0, "across": 0, "sliding": 0}
    for time, name in entries:
        check(name.endswith(".vtm"), f"snapshots.pvd lists {name}, not a multiblock .vtm")
        step = int(name.removeprefix("snapshot_").removesuffix(".vtm"))
        vtm = out / "vtk" / name
        files = {d.get("name"): d.get("file") for d in ET.parse(vtm).getroot().iter("DataSet")}
        check(list(files) == blocks_expected, f"{name}: blocks {list(files)}, expected {blocks_expected}")

        multiblock = read(vtkXMLMultiBlockDataReader, vtm)
        n = multiblock.GetNumberOfBlocks()
        check(n == len(blocks_expected), f"{name}: {n} blocks")
        blocks = {multiblock.GetMetaData(k).Get(vtkCompositeDataSet.NAME()): multiblock.GetBlock(k) for k in range(n)}
        check(set(blocks) == set(files), f"{name}: block names {sorted(blocks)}")
        particles = check_particles(blocks["particles"], f"{name} particles", count)
        contacts = check_contacts(blocks["contacts"], f"{name} contacts")
        # Each dataset on its own reads the same.
        alone = check_particles(read(vtkXMLPolyDataReader, out / "vtk" / files["particles"]), files["particles"], count)
        check(alone == particles, f"{files['particles']}: differs from its block")
        check(check_contacts(read(vtkXMLPolyDataReader, out / "vtk" / files["contacts"]), files["contacts"]) == contacts,
              f"{files['contacts']}: differs from its block")
        if H:
            check_cell(blocks["cell"], f"{name} cell", H)
            check_cell(read(vtkXMLUnstructuredGridReader, out / "vtk" / files["cell"]), files["cell"], H)

        with open(out / "vtk" / f"snapshot_{step:09d}_contacts.csv", newline="") as f:
            reader = csv.DictReader(f)
            check(reader.fieldnames == CSV_COLUMNS, f"{name}: contacts table columns {reader.fieldnames}")
            compare_table(contacts, list(reader), f"{name} contacts table")

        index = {int(i[0]): k for k, i in enumerate(particles["id"])}
        for k in range(len(contacts["id_i"])):
            start = contacts["ends"][k][0]
            check(start == particles["position"][index[int(contacts["id_i"][k][0])]], f"{name}: contact {k} starts off i's centre")
            seen["wall"] += contacts["wall"][k][0] == 0 and contacts["id_j"][k][0] == -1
            seen["sliding"] += contacts["sliding"][k][0] == 1
            if contacts["id_j"][k][0] >= 0:
                j = particles["position"][index[int(contacts["id_j"][k][0])]]
                seen["across"] += math.dist(start, j) > 4 * RADIUS  # j's image, not j, touches i
        # The same instant as particles.csv: its step, time, force, velocities; positions up to
        # whole cells (the snapshot's are wrapped into the cell).
        for pid, k in index.items():
            row = tracked.get((step, pid))
            check(row is not None, f"{name}: particles.csv has no row for step {step}, id {pid}")
            check(abs(float(row["time"]) - time) <= 1e-9 * time + 1e-15, f"{name}: time {time}, particles.csv {row['time']}")
            for array, columns, scale in (("force", "fx fy fz", 1.0), ("velocity", "vx vy vz", 1.0),
                                          ("angular_velocity", "wx wy wz", 1e4)):
                expected = [float(row[c]) for c in columns.split()]
                check(close(particles[array][k], expected, max(scale, *map(abs, expected)), 1e-9),
                      f"{name} id {pid}: {array} {particles[array][k]}, particles.csv {expected}")
            d = [float(row[c]) - x for c, x in zip("xyz", particles["position"][k])]
            if H:  # H^-1 d, for an upper triangular H, is whole
                s3 = d[2] / H[2][2]
                s2 = (d[1] - H[1][2] * s3) / H[1][1]
                s1 = (d[0] - H[0][1] * s2 - H[0][2] * s3) / H[0][0]
                d = [s - round(s) for s in (s1, s2, s3)]
            check(all(abs(x) < 1e-6 * (1 if H else RADIUS) for x in d), f"{name} id {pid}: position off particles.csv's {d}")
    print(f"{case.name}: {len(entries)} snapshots, contacts seen {seen}")
    return seen, bool(H), "wall" in setup


def main():
    granite, work, cases = sys.argv[1], pathlib.Path(sys.argv[2]), [pathlib.Path(c) for c in sys.argv[3:]]
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    sliding = 0
    for case in cases:
        seen, periodic, walls = check_case(granite, case, work)
        check(seen["across"] > 0 or not periodic, f"{case}: no contact across the cell: the case no longer tests it")
        check(seen["wall"] > 0 or not walls, f"{case}: no wall contact: the case no longer tests it")
        sliding += seen["sliding"]
    check(sliding > 0, "no sliding contact: the cases no longer test the flag")
    print("ok")


main()

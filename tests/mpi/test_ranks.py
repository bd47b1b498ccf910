"""One run on many processes: `mpirun -n P granite run` gives the bits of one process for any P
and any thread count, its checkpoints resume on another P, rank 0 writes every file, and a
failure on any rank ends every rank with the CLI's exit code (docs/architecture.md, "Many
processes"). CTest runs this file where the build has MPI, with GRANITE_BINARY and GRANITE_MPIEXEC;
the ranks are oversubscribed on a machine with fewer cores."""
import csv
import filecmp
import json
import os
import pathlib
import subprocess
import time

import pytest

BINARY = os.environ.get("GRANITE_BINARY", str(pathlib.Path(__file__).resolve().parents[2] / "build" / "granite"))
MPIEXEC = os.environ.get("GRANITE_MPIEXEC", "mpirun")
# Open MPI refuses root without these; a rank per core at most without oversubscription.
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")
ENV.pop("GRANITE_TEST_RANK_FAULT", None), ENV.pop("GRANITE_TEST_CUT", None), ENV.pop("GRANITE_TEST_SAVE_PIECE", None)


def granite(ranks, *args, env=None, timeout=900):
    """`granite ARGS` as one process (ranks = 0) or under mpirun -n ranks."""
    launch = [MPIEXEC, "-n", str(ranks), "--oversubscribe", "--bind-to", "none"] if ranks > 0 else []
    return subprocess.run(launch + [BINARY, *map(str, args)], capture_output=True, text=True, env=env or ENV, timeout=timeout)


def run_ok(ranks, *args, threads=1):
    done = granite(ranks, *args, "--threads", threads)
    assert done.returncode == 0, f"{ranks} ranks: exit {done.returncode}: {done.stderr[-3000:]}"
    return done


MATERIAL = """
[[material]]
name = "rock"
young = "5e5kgf/cm2"
poisson = 0.2
density = "2650kg/m3"
friction_angle = 25
"""

SHEAR = """
[stage.control]
kind = "lode-shear"
mean_stress = "5kgf/cm2"
lode = -0.5
axial_strain_rate = {rate}
max_strain_rate = {cap}
relaxation_steps = 10
"""


@pytest.fixture(scope="module")
def random_packing(tmp_path_factory):
    """9,000 polydisperse spheres packed and compressed to 5 kgf/cm2 (on 2 ranks: the packing's
    own runs are distributed too), saved for the sheared runs to start from. 9,000 spheres make
    4 blocks, so that 2, 3 and 4 ranks each get some."""
    work = tmp_path_factory.mktemp("random")
    (work / "prepare.toml").write_text(f"""name = "prepare"
{MATERIAL}
[law]
name = "hertz-mindlin"
[packing]
kind = "random"
count = 9000
min_radius = "0.8e-4m"
max_radius = "1.2e-4m"
seed = 3
pressure = "5kgf/cm2"
packing_friction = 0.1
[integration]
local_damping = 0.05
[[stage]]
name = "isotropic"
steps = 400
control = {{ kind = "isotropic", mean_stress = "5kgf/cm2", max_strain_rate = 50, stress_tolerance = 1e-4 }}
[output]
vtk = false
progress = false
""")
    run_ok(2, "run", work / "prepare.toml", "--out", work / "prepared")
    # Sheared from the saved state: sliding, list rebuilds, inner-list updates and a re-sort
    # (every 1,000 steps) inside the run; VTK snapshots hold every particle and contact.
    (work / "shear.toml").write_text(f"""name = "shear"
{MATERIAL}
[law]
name = "hertz-mindlin"
[packing]
kind = "file"
from = "prepared"
[integration]
local_damping = 0.05
skin = "1e-6m"          # a thin skin: the lists are rebuilt during the shear
[[stage]]
name = "shear"
strain = {{ component = "xx", change = 0.0004 }}
{SHEAR.format(rate=6.8, cap=68)}
[output]
interval = 100
vtk_interval = 700
progress = false
""")
    return work


def fcc_case(path, cubes=13, checkpoint=None):
    """The paper's free FCC array (Mindlin-Deresiewicz, sheared at constant p and Lode parameter),
    13 x 13 x 13 cubes as listed particles whose radii differ by up to 2e-4 (less than their
    overlap), so that contacts differ and some slide; every 700th particle tracked."""
    r, overlap = 1e-4, 9.3e-8
    a = 2.0 ** 0.5 * (2.0 * r - overlap)
    basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
    lines = []
    k = 0
    for i in range(cubes):
        for j in range(cubes):
            for l in range(cubes):
                for b in basis:
                    x = [(i + b[0]) * a, (j + b[1]) * a, (l + b[2]) * a]
                    radius = r * (1.0 - 2e-4 * ((k * 7919) % 1000) / 1000.0)
                    lines.append(f"[[particle]]\nposition = [{x[0]!r}, {x[1]!r}, {x[2]!r}]\nradius = {radius!r}\n"
                                 + ("track = true\n" if k % 700 == 0 else ""))
                    k += 1
    size = cubes * a
    path.write_text(f"""name = "fcc-free"
{MATERIAL}
[law]
name = "mindlin-deresiewicz"
[cell]
size = [{size!r}, {size!r}, {size!r}]
[integration]
local_damping = 0.05
allow_initial_overlap = true  # the array is built overlapping, as the FCC packing is
[[stage]]
name = "isotropic"
steps = 300
control = {{ kind = "isotropic", mean_stress = "5kgf/cm2", max_strain_rate = 50, stress_tolerance = 1e-4 }}
[[stage]]
name = "shear"
strain = {{ component = "xx", value = 0.0012 }}
{SHEAR.format(rate=68, cap=680)}
[output]
interval = 100
vtk = false
progress = false
{f"checkpoint_interval = {checkpoint}" if checkpoint else ""}
""" + "\n".join(lines))


def same_files(a, b, names):
    for name in names:
        assert filecmp.cmp(a / name, b / name, shallow=False), f"{name} differs between {a.name} and {b.name}"


def vtk_files(d):
    return sorted(p.relative_to(d) for p in (d / "vtk").rglob("*") if p.is_file())


def snapshot_data(d):
    """Every snapshot listed in d/vtk/snapshots.pvd as VTK's own readers see it: each block of its
    .vtm by name, its points and arrays (an MPI run's pieces, a multipiece block, joined in rank
    order), and the rows of its contacts table (an MPI run's pieces joined in rank order). The
    parallel .pvtp of each dataset in pieces must read as the joined pieces."""
    import numpy
    import xml.etree.ElementTree as ET
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLMultiBlockDataReader, vtkXMLPPolyDataReader

    def arrays(parts):
        joined = {}
        for part in parts:
            values = {"points": vtk_to_numpy(part.GetPoints().GetData()) if part.GetNumberOfPoints() else numpy.zeros((0, 3))}
            for data in (part.GetPointData(), part.GetCellData()):
                values.update({data.GetArrayName(k): vtk_to_numpy(data.GetArray(k)) for k in range(data.GetNumberOfArrays())})
            for name, a in values.items():
                joined.setdefault(name, []).append(a)
        return {name: (numpy.concatenate(a).shape, numpy.concatenate(a).tobytes()) for name, a in joined.items()}

    def read(reader, path):
        reader.SetFileName(str(path))
        reader.Update()
        assert reader.GetErrorCode() == 0, path
        return reader.GetOutput()

    vtk = d / "vtk"
    seen = {}
    for entry in ET.parse(vtk / "snapshots.pvd").getroot().iter("DataSet"):
        vtm = vtk / entry.get("file")
        tree = read(vtkXMLMultiBlockDataReader(), vtm)
        blocks = {}
        for k in range(tree.GetNumberOfBlocks()):
            block, name = tree.GetBlock(k), tree.GetMetaData(k).Get(tree.NAME())
            pieces = [block.GetPiece(r) for r in range(block.GetNumberOfPieces())] if block.IsA("vtkMultiPieceDataSet") else [block]
            blocks[name] = arrays(pieces)
            if block.IsA("vtkMultiPieceDataSet"):
                assert arrays([read(vtkXMLPPolyDataReader(), vtk / f"{vtm.stem}_{name}.pvtp")]) == blocks[name], f"{vtm.stem}_{name}.pvtp"
        tables = [vtk / f"{vtm.stem}_contacts.csv"]
        if not tables[0].exists():
            tables = sorted(vtk.glob(f"{vtm.stem}_contacts_r*.csv"), key=lambda t: int(t.stem.rsplit("_r", 1)[1]))
        rows = [t.read_text().splitlines() for t in tables]
        assert len({r[0] for r in rows}) == 1, "every piece has the table's header"
        seen[entry.get("file")] = (entry.get("timestep"), blocks, rows[0][:1] + [row for r in rows for row in r[1:]])
    return seen


def same_snapshots(one, out):
    """The snapshots of `out` (an MPI run's, in pieces) hold one process's, point for point."""
    mine, theirs = snapshot_data(one), snapshot_data(out)
    assert mine.keys() == theirs.keys() and mine
    for name in mine:
        assert mine[name] == theirs[name], f"{name} differs between {one.name} and {out.name}"


def test_a_random_packing_grown_on_2_ranks_is_one_process_s(random_packing):
    """The packing's own runs are distributed: each rank's copy of the particles is current only for
    those it moves, so the packing must be taken from the whole state, or each rank would start the
    case from a packing of its own (the history would part from one process's at its first row)."""
    work = random_packing
    run_ok(0, "run", work / "prepare.toml", "--out", work / "prepared-one")
    same_files(work / "prepared-one", work / "prepared", ["history.csv", "state.bin"])


def test_a_sheared_random_packing_has_the_same_bits_on_1_to_4_ranks(random_packing):
    work = random_packing
    run_ok(0, "run", work / "shear.toml", "--out", work / "one")
    one = work / "one"
    summary = json.loads((one / "summary.json").read_text())
    assert summary["counts"]["neighbour_rebuilds"] >= 2, "the run must rebuild its lists"
    assert summary["final"]["sliding_fraction"] > 0, "contacts must slide"
    assert summary["steps"] - 400 > 1000, "the run must cross a re-sort"
    snapshots = vtk_files(one)
    assert len(snapshots) >= 4
    for ranks, threads in [(1, 1), (2, 1), (3, 1), (4, 1), (2, 2)]:
        out = work / f"ranks{ranks}x{threads}"
        run_ok(ranks, "run", work / "shear.toml", "--out", out, threads=threads)
        same_files(one, out, ["history.csv", "state.bin"])
        if ranks == 1:  # one process's files
            assert vtk_files(out) == snapshots
            same_files(one, out, [str(p) for p in snapshots])
        else:  # each rank's pieces, read as one process's datasets
            same_files(one, out, ["vtk/snapshots.pvd"])
            same_snapshots(one, out)
            pieces = sorted((out / "vtk").glob("snapshot_*_particles_r*.vtp"))
            assert len(pieces) == ranks * len(list((one / "vtk").glob("*.vtm")))
        s = json.loads((out / "summary.json").read_text())
        assert s["ranks"]["count"] == ranks
        assert sum(s["ranks"]["blocks"]) == 4 and min(s["ranks"]["blocks"]) >= 1
        if ranks > 1:
            assert s["ranks"]["imbalance"] < 1.5
            assert all(b > 0 for b in s["ranks"]["bytes_per_step"])
            # The rebuilds' halos: each but the start's and the one after the re-sort, which share the records.
            assert s["ranks"]["halo_refreshes"] >= summary["counts"]["neighbour_rebuilds"] - 2 > 0, s["ranks"]
        # Every file is rank 0's: no other rank wrote one of its own.
        assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in one.iterdir())


def test_a_cell_sheared_past_a_shear_strain_of_2_has_the_same_bits_on_3_ranks(random_packing):
    """The subdomains are runs of the curve in the cell's fractional coordinates, so they deform
    with it: the packing loosened while sheared, then sheared at constant volume to a shear strain
    of 2.1 (the cell's edges 64 degrees off their start), with rebuilds throughout, whose halos
    are found among the images of a strongly skewed cell."""
    work = random_packing
    (work / "skewed.toml").write_text(f"""name = "skewed"
{MATERIAL}
[law]
name = "hertz-mindlin"
[packing]
kind = "file"
from = "prepared"
[integration]
local_damping = 0.05
[[stage]]
name = "loosen"
steps = 8000
velocity_gradient = [[0, 3e3, 0], [0, 600, 0], [0, 0, 0]]
[[stage]]
name = "shear"
steps = 12000
velocity_gradient = [[0, 6e3, 0], [0, 0, 0], [0, 0, 0]]
[output]
interval = 500
vtk_interval = 5000
progress = false
""")
    run_ok(0, "run", work / "skewed.toml", "--out", work / "skewed-one")
    one = work / "skewed-one"
    summary = json.loads((one / "summary.json").read_text())
    assert summary["counts"]["neighbour_rebuilds"] > 50
    with open(one / "history.csv", newline="") as f:
        last = list(csv.DictReader(f))[-1]
    assert -2.0 * float(last["strain_xy"]) > 2.0, "the cell must be sheared past a shear strain of 2"
    run_ok(3, "run", work / "skewed.toml", "--out", work / "skewed-three")
    same_files(one, work / "skewed-three", ["history.csv", "state.bin", "vtk/snapshots.pvd"])
    same_snapshots(one, work / "skewed-three")


def test_rebuilds_and_inner_list_updates_read_only_the_halo_and_keep_the_bits(random_packing):
    """The shear with a thicker skin: the lists last, so inner-list updates come between the
    rebuilds. Neither shares the particles' records any more: a rebuild brings each rank the
    positions of the other ranks' particles near its blocks (the halo), an update those of its
    listed pairs' second particles. A particle missed by either changes the lists, or the pairs
    activated, and the state: the runs must be one process's. Nor does a measuring step share the
    records: its sums over the particles are the blocks'."""
    work = random_packing
    case = work / "updates.toml"
    case.write_text((work / "shear.toml").read_text().replace('skin = "1e-6m"', 'skin = "3e-6m"').replace("vtk_interval = 700", "vtk = false"))
    run_ok(0, "run", case, "--out", work / "updates-one")
    counts = json.loads((work / "updates-one" / "summary.json").read_text())["counts"]
    assert counts["neighbour_rebuilds"] >= 2 and counts["inner_list_updates"] >= 10, counts
    for ranks in (2, 3):
        out = work / f"updates-{ranks}"
        run_ok(ranks, "run", case, "--out", out)
        same_files(work / "updates-one", out, ["history.csv", "state.bin"])
        s = json.loads((out / "summary.json").read_text())
        assert s["ranks"]["halo_refreshes"] >= counts["inner_list_updates"], s["ranks"]  # each update its own
        # 33 measuring steps (one every 100), none of which shares the records any more (35 shares before).
        assert s["ranks"]["whole_state_shares"] <= 4, s["ranks"]


def test_checkpoints_with_rolling_and_twisting_resistance_are_one_process_s_on_2_and_3_ranks(random_packing):
    """With rolling and twisting resistance a checkpoint's contacts are three sections (the keys,
    the law's histories, the resistance's), each of which rank 0 takes from every rank in turn, its
    rows in key order, in pieces (on 3 ranks of 4 kB, GRANITE_TEST_SAVE_PIECE: many a rank): the
    checkpoint and the final state must be one process's, byte for byte."""
    work = random_packing
    case = work / "resistance.toml"
    resistance = '[law.rolling]\nfriction = 0.1\ndamping = 0.3\n[law.twisting]\nmodel = "constant-torque"\nfriction = 0.05\n'
    text = (work / "shear.toml").read_text()
    text = text.replace('name = "hertz-mindlin"\n', 'name = "hertz-mindlin"\n' + resistance)
    text = text.replace('from = "prepared"', 'from = "prepared"\ncontacts = false')  # saved without resistance
    case.write_text(text.replace("vtk_interval = 700", "vtk = false\ncheckpoint_interval = 1500"))
    run_ok(0, "run", case, "--out", work / "resistance-one")
    assert (work / "resistance-one" / "checkpoint.bin").stat().st_size > 1e6
    for ranks, piece in [(2, None), (3, "4096")]:
        out = work / f"resistance-{ranks}"
        env = dict(ENV, GRANITE_TEST_SAVE_PIECE=piece) if piece else ENV
        done = granite(ranks, "run", case, "--out", out, env=env)
        assert done.returncode == 0, done.stderr[-3000:]
        same_files(work / "resistance-one", out, ["history.csv", "checkpoint.bin", "state.bin"])


def test_a_rebalance_moves_blocks_between_ranks_and_keeps_the_bits(random_packing):
    """GRANITE_TEST_CUT gives the ranks a poor cut of the 4 blocks until the first re-sort: 1 and 3
    on 2 ranks (cost imbalance about 1.5), 2, 1 and 1 on 3. The re-sort at step 1,000 then
    rebalances: blocks change rank with their particles and contacts in the middle of the shear,
    and the run keeps one process's bits."""
    work = random_packing
    run_ok(0, "run", work / "shear.toml", "--out", work / "rebalance-one")
    for ranks, first_cut, blocks in [(2, "1", [2, 2]), (3, "2,3", [1, 2, 1])]:
        out = work / f"rebalance-{ranks}"
        done = granite(ranks, "run", work / "shear.toml", "--out", out, env=dict(ENV, GRANITE_TEST_CUT=first_cut))
        assert done.returncode == 0, done.stderr[-3000:]
        same_files(work / "rebalance-one", out, ["history.csv", "state.bin"])
        share = json.loads((out / "summary.json").read_text())["ranks"]
        assert share["cuts"] == 2 and share["blocks"] == blocks, share  # the first cut, and one that moved blocks
        assert share["largest_imbalance"] > 1.3, share
        if ranks == 2:
            assert share["imbalance"] < 1.1, share  # 4 blocks on 3 ranks cannot do better than 1.5


def test_a_start_cuts_the_blocks_again_by_cost_once_the_first_list_is_made(tmp_path):
    """A start cuts the 64 blocks of 131,072 FCC spheres by particles (32 and 32), before any pair
    is found. A pair belongs to the block of its lower id, so the first blocks hold more pairs: the
    cut by cost, made at the first list although its imbalance is under the threshold, gives rank
    0 fewer blocks, and the pairs found under the first cut go to their owners with the bits kept."""
    (tmp_path / "fcc.toml").write_text(f"""name = "fcc-cut"
{MATERIAL}
[law]
name = "hertz-mindlin"
[packing]
kind = "fcc"
cubes = [32, 32, 32]
radius = "1e-2cm"
overlap = "9.3e-8m"
[[stage]]
name = "hold"
steps = 20
[output]
interval = 10
vtk = false
""")
    run_ok(0, "run", tmp_path / "fcc.toml", "--out", tmp_path / "one")
    run_ok(2, "run", tmp_path / "fcc.toml", "--out", tmp_path / "two")
    same_files(tmp_path / "one", tmp_path / "two", ["history.csv", "state.bin"])
    share = json.loads((tmp_path / "two" / "summary.json").read_text())["ranks"]
    assert share["cuts"] == 2 and share["blocks"][0] < share["blocks"][1] and sum(share["blocks"]) == 64, share
    assert share["imbalance"] < share["rebalance_threshold"], share


def test_the_free_fcc_array_has_the_same_bits_on_1_to_4_ranks(tmp_path):
    fcc_case(tmp_path / "fcc.toml")
    run_ok(0, "run", tmp_path / "fcc.toml", "--out", tmp_path / "one")
    one = tmp_path / "one"
    assert len((one / "particles.csv").read_text().splitlines()) > 100
    for ranks in (2, 3, 4):
        out = tmp_path / f"ranks{ranks}"
        run_ok(ranks, "run", tmp_path / "fcc.toml", "--out", out)
        same_files(one, out, ["history.csv", "particles.csv", "state.bin"])


CYCLES = """[[stage]]
name = "cycles"
[stage.control]
kind = "cyclic"
amplitude = "0.01%"
cycles = 2
strain_rate = "68/s"
relaxation_steps = 10
yy = { stress = "5kgf/cm2" }
zz = { stress = "5kgf/cm2" }
"""


def test_the_affine_mode_and_a_cyclic_stage_have_the_same_bits_on_2_and_3_ranks(tmp_path):
    """The affine FCC array (particles carried by the cell) and a free one under two strain cycles
    (cycles.csv's moduli and damping ratios come from every step's shared stress)."""
    fcc_case(tmp_path / "fcc.toml", cubes=11)
    text = (tmp_path / "fcc.toml").read_text()
    (tmp_path / "affine.toml").write_text(text.replace("[integration]\n", "[integration]\naffine = true\n"))
    shear = text[text.index('[[stage]]\nname = "shear"'):text.index("[output]")]
    (tmp_path / "cyclic.toml").write_text(text.replace(shear, CYCLES))
    for case, files in (("affine", ["history.csv", "particles.csv", "state.bin"]),
                        ("cyclic", ["history.csv", "particles.csv", "state.bin", "cycles.csv"])):
        run_ok(0, "run", tmp_path / f"{case}.toml", "--out", tmp_path / f"{case}-one")
        if case == "cyclic":
            assert len((tmp_path / "cyclic-one" / "cycles.csv").read_text().splitlines()) == 3  # a header and 2 cycles
        for ranks in (2, 3):
            run_ok(ranks, "run", tmp_path / f"{case}.toml", "--out", tmp_path / f"{case}-{ranks}")
            same_files(tmp_path / f"{case}-one", tmp_path / f"{case}-{ranks}", files)


def with_snapshots(case, interval=400):
    case.write_text(case.read_text().replace("vtk = false", f"vtk_interval = {interval}"))


def test_a_checkpoint_of_2_ranks_resumes_on_3_with_the_same_bits(tmp_path):
    """The snapshots before the checkpoint are in 2 pieces, those after it in 3: the resumed run
    finds the 2-piece ones whole and lists both."""
    fcc_case(tmp_path / "fcc.toml", checkpoint=500)
    with_snapshots(tmp_path / "fcc.toml")
    run_ok(0, "run", tmp_path / "fcc.toml", "--out", tmp_path / "one")
    run_ok(2, "run", tmp_path / "fcc.toml", "--out", tmp_path / "two")
    # The run as it stood at its last checkpoint: its files continue from the checkpoint's extents.
    resumed = tmp_path / "resumed"
    subprocess.run(["cp", "-r", str(tmp_path / "two"), str(resumed)], check=True)
    (resumed / "summary.json").unlink()
    (resumed / "state.bin").unlink()
    snapshots = sorted(v.stem for v in (resumed / "vtk").glob("*.vtm"))
    later = [v for v in snapshots if int(v.split("_")[1]) >= 500]  # after the last checkpoint, at step 500
    assert later and len(later) < len(snapshots)
    for stem in later:
        for f in (resumed / "vtk").glob(stem + "*"):
            f.unlink()
    done = run_ok(3, "run", tmp_path / "fcc.toml", "--resume", resumed)
    assert "results in" in done.stdout
    same_files(tmp_path / "one", resumed, ["history.csv", "particles.csv", "state.bin", "vtk/snapshots.pvd"])
    same_snapshots(tmp_path / "one", resumed)
    for stem in snapshots:
        assert (resumed / "vtk" / f"{stem}_particles_r2.vtp").exists() == (stem in later), stem


def test_a_checkpoint_gathers_the_contact_lists_on_rank_0_alone(tmp_path):
    """Checkpoints every 100 steps against none: what they add to each rank's received bytes. Rank
    0, which writes them, receives rank 1's pairs and histories; rank 1 only rank 0's particle
    records (before, it received the whole list too, as much as rank 0)."""
    received = {}
    for checkpoint in (100, None):
        fcc_case(tmp_path / "fcc.toml", cubes=11, checkpoint=checkpoint)
        out = tmp_path / f"every{checkpoint}"
        run_ok(2, "run", tmp_path / "fcc.toml", "--out", out)
        s = json.loads((out / "summary.json").read_text())
        received[checkpoint] = [b * s["steps"] for b in s["ranks"]["received_bytes_per_step"]]
    added = [a - b for a, b in zip(received[100], received[None])]
    assert added[0] > 10e6, added  # 9 checkpoints of about 1.4 MB of lists
    assert 0 < added[1] < 0.3 * added[0], added
    same_files(tmp_path / "every100", tmp_path / "everyNone", ["history.csv", "particles.csv"])
    # The same final state, past the header (its case fingerprint, which the interval is part of).
    assert (tmp_path / "every100" / "state.bin").read_bytes()[20:] == (tmp_path / "everyNone" / "state.bin").read_bytes()[20:]


def test_a_snapshot_piece_one_rank_cannot_write_fails_every_rank_and_leaves_none_of_the_snapshot(tmp_path):
    fcc_case(tmp_path / "fcc.toml", cubes=11, checkpoint=500)
    with_snapshots(tmp_path / "fcc.toml")
    run_ok(2, "run", tmp_path / "fcc.toml", "--out", tmp_path / "two")
    (tmp_path / "two" / "summary.json").unlink()
    (tmp_path / "two" / "state.bin").unlink()
    last = sorted((tmp_path / "two" / "vtk").glob("*.vtm"))[-1].stem
    for f in (tmp_path / "two" / "vtk").glob(last + "*"):
        f.unlink()
    (tmp_path / "two" / "vtk" / f"{last}_contacts_r1.csv.tmp").mkdir()  # in the way of rank 1's table alone
    started = time.monotonic()
    done = granite(2, "run", tmp_path / "fcc.toml", "--resume", tmp_path / "two", timeout=120)
    assert done.returncode == 2, done.stderr[-3000:]
    said = [l for l in done.stderr.splitlines() if l.startswith("granite:")]
    assert len(said) == 1 and said[0].startswith("granite: rank 1: ") and f"{last}_contacts_r1.csv.tmp: cannot write the contacts table" in said[0], said
    assert sorted(f.name for f in (tmp_path / "two" / "vtk").glob(last + "*")) == [f"{last}_contacts_r1.csv.tmp"]
    assert last not in (tmp_path / "two" / "vtk" / "snapshots.pvd").read_text()
    assert time.monotonic() - started < 100


def test_a_fault_on_rank_1_alone_ends_every_rank_with_exit_3(tmp_path):
    fcc_case(tmp_path / "fcc.toml")
    started = time.monotonic()
    done = granite(3, "run", tmp_path / "fcc.toml", "--out", tmp_path / "out", "--threads", 1,
                   env=dict(ENV, GRANITE_TEST_RANK_FAULT="1:120"), timeout=120)
    assert done.returncode == 3, done.stderr
    assert "rank 1 of 3 (alone): numerical fault: a fault raised on rank 1 alone at step 120" in done.stderr
    assert time.monotonic() - started < 100


def test_a_fault_every_rank_finds_is_said_once_with_exit_3(tmp_path):
    """An unstable time step: the runaway overlap is found by the rank whose block holds the pair
    and shared with the block totals, so that every rank stops at the same step with the same
    diagnosis, and the state at the fault is written whole."""
    fcc_case(tmp_path / "fcc.toml")
    text = (tmp_path / "fcc.toml").read_text().replace("[integration]\n", "[integration]\ntime_step = 5e-7\nallow_unstable_time_step = true\n")
    (tmp_path / "unstable.toml").write_text(text)
    one = granite(0, "run", tmp_path / "unstable.toml", "--out", tmp_path / "one")
    many = granite(3, "run", tmp_path / "unstable.toml", "--out", tmp_path / "three")
    assert one.returncode == 3 and many.returncode == 3, many.stderr
    said_once = [l.replace(str(tmp_path / "one"), "OUT") for l in one.stderr.splitlines() if l.startswith("granite:")]
    assert any(l.startswith("granite: numerical fault: runaway overlap: particles") for l in said_once)
    said = [l.replace(str(tmp_path / "three"), "OUT") for l in many.stderr.splitlines() if l.startswith("granite:")]
    assert said == said_once
    assert filecmp.cmp(tmp_path / "one" / "fault.bin", tmp_path / "three" / "fault.bin", shallow=False)


def test_bad_input_is_said_once_with_exit_2(tmp_path):
    fcc_case(tmp_path / "fcc.toml", cubes=2)
    (tmp_path / "bad.toml").write_text((tmp_path / "fcc.toml").read_text().replace("poisson = 0.2", "poisson = 0.7"))
    done = granite(3, "run", tmp_path / "bad.toml", "--out", tmp_path / "out")
    assert done.returncode == 2
    said = [l for l in done.stderr.splitlines() if l.startswith("granite:")]
    assert said == ["granite: " + str(tmp_path / "bad.toml") + ":6: key 'material[0].poisson': expected a number in (-1, 0.5), got 0.7"]
    assert not (tmp_path / "out").exists()


def test_only_the_run_command_runs_under_mpirun(tmp_path):
    done = granite(2, "study", "paper", "--out", tmp_path / "study")
    assert done.returncode == 2
    said = [l for l in done.stderr.splitlines() if l.startswith("granite:")]
    assert len(said) == 1 and "only `granite run`" in said[0]
    assert not (tmp_path / "study").exists()


def test_the_output_directory_is_refused_once_and_left_alone(tmp_path):
    fcc_case(tmp_path / "fcc.toml", cubes=2)
    out = tmp_path / "out"
    out.mkdir()
    (out / "history.csv").write_text("a user's file\n")
    done = granite(2, "run", tmp_path / "fcc.toml", "--out", out)
    assert done.returncode == 2
    said = [l for l in done.stderr.splitlines() if l.startswith("granite:") and not l.startswith("granite: warning:")]
    assert len(said) == 1 and str(out) in said[0]
    assert (out / "history.csv").read_text() == "a user's file\n"


def test_rough_walls_and_their_servo_have_the_same_bits_on_2_ranks(tmp_path):
    """A layer periodic in x and y between two rough walls (glued spheres), consolidated by the top
    wall's servo and sheared by its motion: every rank evaluates every wall contact, and every
    rank's servo reads the glued spheres' loads. 5,450 spheres make 2 blocks."""
    (tmp_path / "walls.toml").write_text(f"""name = "walls"
{MATERIAL}
[law]
name = "hertz-mindlin"
[cell]
size = ["3.2e-3m", "3.2e-3m", "7.2e-3m"]
periodic_axes = "xy"
[[wall]]
name = "bottom"
point = [0, 0, "-2e-4m"]
normal = [0, 0, 1]
glued_radius = "1e-4m"
[[wall]]
name = "top"
point = [0, 0, "7.4e-3m"]
normal = [0, 0, -1]
glued_radius = "1e-4m"
[integration]
local_damping = 0.1
mass_scaling = 1e6
[packing]
kind = "gas"
count = 5000
min_radius = "0.8e-4m"
max_radius = "1.2e-4m"
seed = 3
[[stage]]
name = "consolidate"
stress_reached = true
steps = 200000
[stage.wall_servo]
stress = {{ top = "5kgf/cm2" }}
[[stage]]
name = "shear"
steps = 1500
wall_velocity = {{ top = ["1.2e-3m/s", 0, 0] }}
[stage.wall_servo]
stress = {{ top = "5kgf/cm2" }}
relaxation_steps = 30
[output]
interval = 500
progress = false
""")
    run_ok(0, "run", tmp_path / "walls.toml", "--out", tmp_path / "one")
    summary = json.loads((tmp_path / "one" / "summary.json").read_text())
    assert summary["final"]["contacts"] > 5000 and summary["final"]["sliding_fraction"] > 0
    assert summary["counts"]["neighbour_rebuilds"] > 10
    run_ok(2, "run", tmp_path / "walls.toml", "--out", tmp_path / "two")
    same_files(tmp_path / "one", tmp_path / "two", ["history.csv", "walls.csv", "state.bin"])
    same_snapshots(tmp_path / "one", tmp_path / "two")


def test_a_box_of_six_plane_walls_has_the_same_bits_on_2_and_3_ranks_and_its_wall_contacts_in_the_last_piece(tmp_path):
    """6,000 spheres of a gas pushed together by six servoed plane walls (3 blocks): every rank
    evaluates every wall contact, and the last rank's pieces hold them."""
    walls = "".join(f"""[[wall]]
name = "{name}"
point = [{point}]
normal = [{normal}]
""" for name, point, normal in [("x-", "0, 0, 0", "1, 0, 0"), ("x+", '"4.6e-3m", 0, 0', "-1, 0, 0"),
                                ("y-", "0, 0, 0", "0, 1, 0"), ("y+", '0, "4.6e-3m", 0', "0, -1, 0"),
                                ("bottom", "0, 0, 0", "0, 0, 1"), ("top", '0, 0, "4.6e-3m"', "0, 0, -1")])
    (tmp_path / "box.toml").write_text(f"""name = "box"
{MATERIAL}
[law]
name = "hertz-mindlin"
[cell]
size = ["4.6e-3m", "4.6e-3m", "4.6e-3m"]
periodic = false
[packing]
kind = "gas"
count = 6000
min_radius = "0.8e-4m"
max_radius = "1.2e-4m"
seed = 5
{walls}
[integration]
local_damping = 0.1
mass_scaling = 1e6
[[stage]]
name = "consolidate"
steps = 3000
[stage.wall_servo]
stress = {{ "x-" = "5kgf/cm2", "x+" = "5kgf/cm2", "y-" = "5kgf/cm2", "y+" = "5kgf/cm2", bottom = "5kgf/cm2", top = "5kgf/cm2" }}
[output]
interval = 100
vtk_interval = 500
progress = false
""")
    run_ok(0, "run", tmp_path / "box.toml", "--out", tmp_path / "one")
    for ranks in (2, 3):
        out = tmp_path / f"ranks{ranks}"
        run_ok(ranks, "run", tmp_path / "box.toml", "--out", out)
        same_files(tmp_path / "one", out, ["history.csv", "walls.csv", "state.bin", "vtk/snapshots.pvd"])
        same_snapshots(tmp_path / "one", out)
        last = sorted((out / "vtk").glob("*.vtm"))[-1].stem
        wall_rows = [sum(row.split(",")[1] == "-1" for row in (out / "vtk" / f"{last}_contacts_r{r}.csv").read_text().splitlines()[1:])
                     for r in range(ranks)]
        assert wall_rows[:-1] == [0] * (ranks - 1) and wall_rows[-1] > 10, wall_rows


def test_a_deposit_under_gravity_with_rolling_resistance_has_the_same_bits_on_3_ranks(tmp_path):
    """5,000 spheres of a gas fall under gravity onto a floor, in a cell periodic along x and y
    (3 blocks), with rolling resistance: contacts form everywhere, the lists are rebuilt hundreds of
    times, the re-sorts move blocks between ranks as the spheres settle, and the wall contacts
    grow."""
    (tmp_path / "deposit.toml").write_text(f"""name = "deposit"
{MATERIAL}
[law]
name = "hertz-mindlin"
[law.rolling]
model = "epsd"
friction = 0.1
[cell]
size = ["4e-3m", "4e-3m", "5e-3m"]
periodic_axes = "xy"
[packing]
kind = "gas"
count = 5000
min_radius = "0.8e-4m"
max_radius = "1.2e-4m"
seed = 11
[[wall]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]
[[wall]]
name = "lid"
point = [0, 0, "5e-3m"]
normal = [0, 0, -1]
[integration]
local_damping = 0.05
gravity = [0, 0, "-1e4m/s2"]
[[stage]]
name = "fall"
steps = 40000
[output]
interval = 1000
vtk_interval = 10000
progress = false
""")
    run_ok(0, "run", tmp_path / "deposit.toml", "--out", tmp_path / "one")
    summary = json.loads((tmp_path / "one" / "summary.json").read_text())
    assert summary["counts"]["neighbour_rebuilds"] > 100 and summary["counts"]["wall_contacts"] > 100, summary["counts"]
    assert summary["final"]["sliding_fraction"] > 0.1
    run_ok(3, "run", tmp_path / "deposit.toml", "--out", tmp_path / "three")
    same_files(tmp_path / "one", tmp_path / "three", ["history.csv", "walls.csv", "state.bin", "vtk/snapshots.pvd"])
    same_snapshots(tmp_path / "one", tmp_path / "three")


def test_ranks_without_a_block_are_said_and_change_nothing(tmp_path):
    fcc_case(tmp_path / "fcc.toml", cubes=2)
    run_ok(0, "run", tmp_path / "fcc.toml", "--out", tmp_path / "one")
    done = run_ok(3, "run", tmp_path / "fcc.toml", "--out", tmp_path / "three")
    idle = [l for l in done.stderr.splitlines() if "no work" in l]
    assert idle == ["granite: warning: 32 spheres make 1 block (one per 2,048 spheres): 2 of the 3 ranks have no work"]
    same_files(tmp_path / "one", tmp_path / "three", ["history.csv", "particles.csv", "state.bin"])

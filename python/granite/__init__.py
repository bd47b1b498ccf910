"""Granite from Python: cases, runs, sweeps and post-processing (docs/python.md).

The time steps run in C++ (the granite library, the same objects as the ``granite`` command), so
a case run here gives the bits ``granite run`` gives. A case is a nested dict of TOML values
checked by the one case reader: every key, unit string and message is the case file's.

    import granite
    case = granite.Case.from_toml("examples/triaxial-random.toml")
    case["material"][0]["friction_angle"] = 30
    sim = granite.Simulation(case)
    sim.run()
    print(sim.history["q"][-1] / sim.history["p"][-1])
"""
import copy
import math
import os
import sys

from . import _core
from ._core import CaseError, CheckpointError, InputError, NumericalFault
from . import study

__all__ = ["Case", "Simulation", "History", "calibrate", "law_histories", "rank", "ranks", "study", "CaseError", "CheckpointError", "InputError",
           "NumericalFault", "version"]
version = _core.version


def calibrate(young=None, poisson=None, radius=None, pressure=None, contacts_per_cell=None, coordination=None,
              solid_fraction=None, friction_angle=None):
    """The linear contact stiffness of equal spheres under a mean stress (the paper's eqs 1-8).

    Returns what ``granite calibrate --json`` prints, a dict of SI values. Each argument is a number
    (SI; friction_angle in degrees) or a string with a unit ("4.9e10Pa", "5kgf/cm2", "0.1mm",
    "25deg"). young, poisson, radius and pressure are required; the packing is an FCC array
    (contacts_per_cell 24, the default, or 12 as eq (7) is printed) or a general one (coordination
    and solid_fraction together). friction_angle adds mu = tan(phi) and the Coulomb limit mu p_n.
    Bad input raises InputError (a ValueError) with the command's message.
    """
    def text(value):
        return None if value is None else (value if isinstance(value, str) else repr(value))
    return _core.calibrate(text(young), text(poisson), text(radius), text(pressure), text(contacts_per_cell),
                           text(coordination), text(solid_fraction), text(friction_angle))


def law_histories():
    """What each contact law keeps per contact, as Simulation.contacts["state"] gives it: a dict of
    law name -> list of (field, numbers per contact, meaning), in the law's declared order."""
    return _core.law_histories()


class Case:
    """A case: the sections of a case file (docs/case-file.md) as a nested dict of TOML values.

    ``Case(dict)`` takes a dict such as ``tomllib`` gives; ``Case.from_toml(path)`` reads a file.
    Item access edits it in place (``case["law"]["kt_over_kn"] = 0.7``, ``case["stage"].append({...})``);
    ``data`` is the dict itself. Nothing is checked until ``validate()`` or a Simulation: then a bad
    value raises CaseError (a ValueError) with the message ``granite run`` prints, with the file's
    line for a value the file gave and the key alone for one set here. Relative paths in the case
    (packing.from) are from the case file's folder, or from ``folder`` (default: the working
    directory).
    """

    def __init__(self, data=None, *, name="case", folder=None):
        self.data = {} if data is None else (data.data if isinstance(data, Case) else data)
        self._name = name
        self._folder = os.getcwd() if folder is None else os.fspath(folder)
        self._text = None
        self._default_name = "case"

    @classmethod
    def from_toml(cls, path):
        """Reads a case file; a syntax error raises CaseError with its line."""
        path = os.fspath(path)
        data, text = _core.read_case_file(path)
        case = cls(data, name=path, folder=os.path.dirname(path))
        case._text = text
        case._default_name = os.path.splitext(os.path.basename(path))[0]
        return case

    def _origin(self):
        return {"name": self._name, "text": self._text, "folder": self._folder, "default_name": self._default_name}

    def __getitem__(self, key):
        return self.data[key]

    def __setitem__(self, key, value):
        self.data[key] = value

    def __delitem__(self, key):
        del self.data[key]

    def __contains__(self, key):
        return key in self.data

    def __iter__(self):
        return iter(self.data)

    def get(self, key, default=None):
        """A section, or ``default`` where the case has none."""
        return self.data.get(key, default)

    def keys(self):
        """The sections' names."""
        return self.data.keys()

    def items(self):
        """The sections' names and contents."""
        return self.data.items()

    def setdefault(self, key, default):
        """A section, added as ``default`` where the case has none (``case.setdefault("output", {})``)."""
        return self.data.setdefault(key, default)

    def copy(self):
        """A deep copy (each member of a sweep edits its own)."""
        other = copy.copy(self)
        other.data = copy.deepcopy(self.data)
        return other

    def validate(self):
        """Checks every key as ``granite run`` does, without building the packing; returns the
        reader's warnings (a list of strings). Raises CaseError."""
        return _core.check_case(self.data, self._origin())

    def to_toml(self):
        """The case as TOML text, which Case.from_toml and ``granite run`` read back to the same case."""
        return _core.to_toml(self.data, self._origin())

    def write(self, path):
        """Writes to_toml() to a file."""
        with open(path, "w", encoding="utf-8") as out:
            out.write(self.to_toml())

    def __repr__(self):
        return f"Case({self.data!r})"


class History(dict):
    """A run's history.csv columns (docs/output.md) as numpy arrays, one entry per output row,
    plus "stage" (a list of stage names)."""

    def to_pandas(self):
        """A pandas DataFrame of the columns (pandas must be installed: Debian's python3-pandas)."""
        import pandas
        return pandas.DataFrame(dict(self))


def _launched_processes():
    """How many processes the MPI launcher that started this one started (1 without one)."""
    for variable in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE"):
        if int(os.environ.get(variable, "1") or "1") > 1:
            return int(os.environ[variable])
    return 1


def _join_processes():
    """Under mpirun each Simulation's run is shared among the processes, as ``mpirun -n P granite
    run`` shares it (docs/python.md, "Many processes"): mpi4py starts MPI (or the script already
    did), and the module joins it. Every process must run the same script."""
    processes = _launched_processes()
    if processes == 1 and "mpi4py.MPI" not in sys.modules:
        return
    if not _core.built_with_mpi:
        raise RuntimeError(f"granite: this is one of {processes} MPI processes, and this build of the module has no MPI "
                           "(GRANITE_MPI off, or Open MPI missing when it was built): run one process, or build it with Open MPI")
    try:
        import mpi4py
        if "mpi4py.MPI" not in sys.modules:
            # The level the module needs: one thread at a time calls MPI (the one stepping), not
            # mpi4py's default MPI_THREAD_MULTIPLE, whose locks it has no use for.
            mpi4py.rc.thread_level = "serialized"
        from mpi4py import MPI  # noqa: F401  (importing it starts MPI)
    except ImportError as e:
        raise RuntimeError(f"granite: this is one of {processes} MPI processes: the module shares a run among them through "
                           "mpi4py, which this Python lacks (Debian: python3-mpi4py; scripts/install-deps.sh installs it)") from e
    _core.join_mpi()


def rank():
    """This process's rank in an MPI run (0 in one process): rank 0 writes every file but the VTK snapshots' pieces."""
    _join_processes()
    return _core.rank()


def ranks():
    """The processes that share each Simulation's run (1 without mpirun)."""
    _join_processes()
    return _core.ranks()


class Simulation:
    """A running case. The stages run in order: ``run()`` all that are left, ``run_stage(name or
    index)`` the next one, ``step(n)`` n time steps of the programme (into later stages as they
    come). Each stops between two steps and the next call goes on from there, with the bits of one
    uninterrupted run. Ctrl-C raises KeyboardInterrupt between two steps, the state consistent.

    ``threads``: OpenMP threads (default: OMP_NUM_THREADS, else every core; results do not depend
    on it). ``out``: a directory to write what ``granite run --out`` writes (history.csv,
    particles.csv, walls.csv, vtk/, and once every stage has run state.bin, cycles.csv,
    summary.json); ``force`` lets it replace an earlier run's files there, as ``--force`` does.
    ``on_output``: called at every output with the history row (a dict of the history.csv
    columns); a true return ends the stage there (its ended_by is "observer").
    ``contacts_every_output``: keep ``contacts`` at every output, not only at a stage's end.

    Edits of ``case`` take effect at the next run_stage, run or step: the simulation is made anew
    from the edited case and takes the running state (particles, contacts and their histories, the
    cell, walls and clock). Materials' friction and stiffness, the law's parameters, the
    integration's damping and time step, and the stages not finished may change; the law's kind
    (what its histories hold), the walls and the cell may not (CaseError). Particle masses stay
    those of the start.
    """

    def __init__(self, case, threads=None, *, out=None, force=False, on_output=None, contacts_every_output=False):
        self._start(case, threads, out, force, on_output, contacts_every_output, None)

    def _start(self, case, threads, out, force, on_output, contacts_every_output, checkpoint):
        _join_processes()
        self.case = case if isinstance(case, Case) else Case(case)
        self._applied = copy.deepcopy(self.case.data)
        self._core = _core.Simulation(self.case.data, self.case._origin(), threads, None if out is None else os.fspath(out),
                                      force, contacts_every_output, checkpoint)
        self._core.on_output = on_output

    @classmethod
    def load(cls, path, case=None, threads=None, *, out=None, on_output=None, contacts_every_output=False):
        """A simulation saved by save(path), going on bit for bit. ``case`` defaults to the case
        save() wrote beside it (path + ".toml"); a checkpoint.bin of ``granite run`` loads with
        its case file. With ``out``, continues the files a run with that output directory wrote."""
        path = os.fspath(path)
        if case is None:
            case = Case.from_toml(path + ".toml")
        sim = cls.__new__(cls)
        sim._start(case, threads, out, False, on_output, contacts_every_output, path)
        return sim

    def save(self, path):
        """Writes a checkpoint (the format of checkpoint.bin) to path and the case to path + ".toml"
        (in an MPI run: rank 0, every rank taking part)."""
        path = os.fspath(path)
        self._apply()
        self._core.save(path, self.case.to_toml())

    def _apply(self):
        if self.case.data != self._applied:
            self._core.apply(self.case.data, self.case._origin())
            self._applied = copy.deepcopy(self.case.data)

    def run(self):
        """Runs every stage left."""
        self._apply()
        self._core.run()
        return self

    def run_stage(self, stage):
        """Runs the next stage, given by name or index (stages run in order)."""
        self._apply()
        names = self._core.stage_names
        if isinstance(stage, str):
            if stage not in names:
                raise InputError(f"no stage '{stage}'; the stages are {', '.join(names)}")
            stage = names.index(stage)
        if not 0 <= stage < len(names):
            raise IndexError(f"stage {stage}: the case has {len(names)} stages")
        self._core.run_stage(stage)
        return self

    def step(self, n=1):
        """Runs n time steps of the stages (the current stage's servo and outputs included)."""
        self._apply()
        self._core.step(n)
        return self

    @property
    def on_output(self):
        """The function called with each output's history row (None: none); settable between runs."""
        return self._core.on_output

    @on_output.setter
    def on_output(self, f):
        self._core.on_output = f

    @property
    def finished(self):
        """Whether every stage has run."""
        return self._core.stage_index >= len(self._core.stage_names)

    @property
    def stage(self):
        """The name of the stage running or next, None once every stage has run."""
        names = self._core.stage_names
        return names[self._core.stage_index] if self._core.stage_index < len(names) else None

    @property
    def stages(self):
        """The finished stages: name, steps, time (s), ended_by."""
        return self._core.stages

    @property
    def history(self):
        """Every output row so far (a History: history.csv's columns as numpy arrays; copies)."""
        return History(self._core.history)

    @property
    def measurement(self):
        """The last output's measurement (summary.json's form: stress and strain tensors, p, q,
        Lode parameter, coordination, energies, walls), SI; None before the first."""
        return self._core.measurement

    def _last(self, key):
        m = self._core.measurement
        return None if m is None else m[key]

    stress = property(lambda self: None if self._last("stress") is None else _matrix(self._last("stress")),
                      doc="Stress tensor at the last output, Pa, compression positive (a 3x3 array).")
    strain = property(lambda self: None if self._last("strain") is None else _matrix(self._last("strain")),
                      doc="Engineering strain at the last output, compression positive (a 3x3 array).")
    p = property(lambda self: self._last("p"), doc="Mean stress at the last output, Pa.")
    q = property(lambda self: self._last("q"), doc="Deviator stress sqrt(3 J2) at the last output, Pa.")
    lode = property(lambda self: self._last("lode"), doc="Lode parameter at the last output.")
    coordination = property(lambda self: self._last("coordination"), doc="Contacts per sphere at the last output.")

    # The particles, in the engine's store order (re-sorted along a space-filling curve now and then:
    # ``ids`` names each row). Read-only views of the particle records, no copy, except where noted.
    ids = property(lambda self: self._core.ids, doc="Each row's particle id (its index in the case), a view.")
    positions = property(lambda self: self._core.positions,
                         doc="Centres wrapped into the periodic cell, m (N x 3): a copy, computed.")
    unwrapped_positions = property(lambda self: self._core.unwrapped_positions,
                                   doc="Centres as the engine holds them, never wrapped, m (N x 3), a view.")
    velocities = property(lambda self: self._core.velocities,
                          doc="Velocities relative to the cell's homogeneous flow (v - L x), m/s, half-step values (N x 3), a view.")
    spins = property(lambda self: self._core.spins, doc="Angular velocities, rad/s (N x 3), a view.")
    radii = property(lambda self: self._core.radii, doc="Radii, m (N), a view.")
    masses = property(lambda self: self._core.masses, doc="Masses after mass scaling, kg (N), a view.")
    materials = property(lambda self: self._core.materials, doc="Material indices (N), a view.")
    fixed = property(lambda self: self._core.fixed, doc="Whether each particle is fixed (N): a copy.")
    forces = property(lambda self: self._core.forces, doc="Forces of the last step, N (N x 3), a view.")
    torques = property(lambda self: self._core.torques, doc="Torques of the last step, N m (N x 3), a view.")

    @property
    def contacts(self):
        """The contacts at the last stage's end (at every output with contacts_every_output), a dict of numpy arrays (copies): i, j (particle ids; j = -1 for a
        wall), wall (its index, -1 between spheres), point (m), branch (from i's centre to j's image
        centre or to the contact point on a wall, m), force (on j, N), normal_force and
        tangential_force (its parts along and across the branch, N), sliding (at the Coulomb limit),
        state (the law's contact history field by field, as law_histories() lists it, e.g.
        mindlin-deresiewicz's turning_direction, the loading branch), step and time."""
        return self._core.contacts

    cell = property(lambda self: self._core.cell, doc="The periodic cell's edge vectors H as columns, m (3x3); None without a cell.")
    velocity_gradient = property(lambda self: self._core.velocity_gradient,
                                 doc="The cell's velocity gradient L, 1/s (3x3); None without a cell.")
    time = property(lambda self: self._core.time, doc="Simulated time, s.")
    current_step = property(lambda self: self._core.current_step, doc="Steps taken.")
    time_step = property(lambda self: self._core.time_step, doc="The time step, s.")
    law = property(lambda self: self._core.law, doc="The contact law's name.")
    summary = property(lambda self: self._core.summary,
                       doc="summary.json's content once every stage has run (None before).")


def _matrix(rows):
    import numpy
    return numpy.array(rows, dtype=float)

"""The paper's studies, run from Python: each returns the study's summary.json as a dict and, with
``out``, writes the study's files there (as ``granite study ... --out``; the plots are the
command's: run scripts/plot_study.py or plot_cyclic.py on the directory)."""
import os

from . import _core


def _one_process():
    """A study is many small runs in one process: under mpirun each process would run all of them
    and write the same files (`granite study` refuses mpirun too)."""
    from . import _launched_processes
    if _launched_processes() > 1:
        raise RuntimeError(f"granite: a study runs in one process, and this is one of {_launched_processes()} MPI processes: "
                           "run it without mpirun")


def paper(packing="fcc", particles=2000, seed=1, strain=0.005, free_runs=True, rolling_friction=0.0, out=None, force=False):
    """``granite study paper``: the FCC array (or a random packing of ``particles``) sheared at
    constant mean stress and Lode parameter with every law, against the paper's figures."""
    _one_process()
    return _core.study("paper", packing, particles, seed, strain, free_runs, [], rolling_friction, os.fspath(out) if out else "", force)


def cyclic(packing="fcc", particles=1000, seed=1, amplitudes=None, rolling_friction=0.0, out=None, force=False):
    """``granite study cyclic``: modulus degradation and damping of every law from cyclic triaxial
    tests at strain ``amplitudes`` (default the study's own, 1e-6 to 1e-3)."""
    _one_process()
    return _core.study("cyclic", packing, particles, seed, 0.005, True, list(amplitudes or []), rolling_friction, os.fspath(out) if out else "",
                       force)

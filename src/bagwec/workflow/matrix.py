"""``bagwec power-matrix``: mean power over a grid of sea states, and the annual energy at a site.

Conventions of IEC TS 62600-100 / -101: a sea state is (Hm0, Te) with Hm0 = 4 sqrt(m0) and
the energy period Te = 2 pi m_{-1} / m0; its spectrum is a JONSWAP (gamma 3.3 by default)
or a Bretschneider (the two-parameter Pierson-Moskowitz, gamma = 1) of that Hm0 and Te
(`bagwec.timedomain.waves.iec_spectrum`: Tp = Te / (Te/Tp), the ratio integrated from the
spectrum itself). Per cell (Hm0_i, Te_j) and seed k, `matrix_cell` runs the case's nonlinear
model (`bagwec.workflow.simulate.simulate_case`, compiled CVODES right-hand side) in the
realisation of seed k, whose repeat period is the analysis window W:

- the nonlinear mean power is the mean PTO power over the last W seconds (after a
  transient of `TRANSIENT_PERIODS` peak periods, the first `RAMP_PERIODS` of them a ramp);
- the linear spectral mean power is the frequency model's spectral sum over the same
  components, P_lin = sum_k a_k^2 P(w_k) (`bagwec.validation.analysis`), the same for
  every seed (deterministic amplitudes);
- the omnidirectional energy flux J = rho g int S c_g dw (finite depth,
  `bagwec.timedomain.waves.energy_flux`), the capture width CW = P / J and the
  capture-width ratio CWR = CW / B, B the device's widest wetted diameter at its mean
  equilibrium (float waterplane, bag, cylinder);
- the validity status: "ok", or the validity limit that stopped a seed's run, by name
  (`bagwec.timedomain.model.LIMIT_NAMES`, or "integration_failure", or "error: ..." for a
  task that raised); a cell that is not "ok" has no nonlinear mean power (NaN) and counts
  as producing nothing in the annual energy (the device is shut down in that sea).

Annual energy from a scatter diagram (`read_scatter`, probabilities p over Hm0 x Te):
AEP = sum p P(Hm0, Te) x 8766 h, P interpolated bilinearly on the grid (zero outside it,
the probability outside is reported), and the mean capture-width ratio
sum p P / (B sum p J).

Resumable output: each task writes ``DIR/cells/hm0=<h>_te=<t>_seed=<k>.json`` as it
finishes (atomic rename, tagged with the hash of everything that determines it); a rerun
of the same command computes only the missing cells. ``power_matrix.nc``,
``power_matrix.md``, ``power_matrix.png`` and, last, ``summary.json`` (``"complete": true``)
are written only when every cell is there; the outputs of an earlier run are removed first,
so a folder without ``summary.json`` is never a finished matrix.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from bagwec.config.jsonsafe import dumps

__all__ = ["HOURS_PER_YEAR", "SPECTRA", "RTOL", "ATOL", "MIN_ENERGY_FRACTION", "RAMP_PERIODS",
           "TRANSIENT_PERIODS", "SAMPLES_PER_PERIOD", "parse_grid", "read_scatter",
           "Scatter", "MatrixJob", "MatrixOutcome", "matrix_cell", "power_matrix",
           "annual_energy", "characteristic_width", "matrix_markdown", "cell_name"]

#: Hours in a mean year (IEC TS 62600-100, MHKiT) [h].
HOURS_PER_YEAR = 8766.0
#: ``--spectrum`` -> the JONSWAP peak enhancement it fixes (None: ``--gamma``, default 3.3).
SPECTRA = {"jonswap": None, "bretschneider": 1.0}
DEFAULT_GAMMA = 3.3
#: Least share of m0 that must lie inside the BEM database's frequency range [-] (Hm0 of
#: the realisation within 5 % of the nominal one).
MIN_ENERGY_FRACTION = 0.90
#: Start-up ramp and discarded transient of every cell, in peak periods [-].
RAMP_PERIODS = 5.0
TRANSIENT_PERIODS = 10.0
#: Output samples per peak period (max excursions and tension are taken on them) [-].
SAMPLES_PER_PERIOD = 40
#: CVODES tolerances of the cells (benchmarks/bench_matrix_engine.py, case M, 240 s windows:
#: mean power within 4.3e-4 and max |z_top| within 6.3e-4 of rtol 1e-9, at a third of the
#: cost of rtol 1e-6; the seed-to-seed spread of the mean power is larger)
RTOL = 1e-4
ATOL = 1e-7
#: Version of the cell recipe, part of the job hash (change it when a cell's result would).
CELL_RECIPE = 1
FINAL_FILES = ("summary.json", "power_matrix.nc", "power_matrix.md", "power_matrix.png")


# --- input ------------------------------------------------------------------------------

def parse_grid(text, option: str, unit: str) -> np.ndarray:
    """``A:B:N`` -> N values from A to B inclusive (``A`` alone: one value).

    Raises
    ------
    ValueError
        Not of that form, A or B not positive and finite, B < A, N not an integer in
        [1, 1000], or N = 1 with A != B.
    """
    raw = str(text).strip()
    parts = raw.split(":")
    form = f"{option} = {raw!r}: must be A:B:N (N values from A to B [{unit}]) or one value"
    try:
        if len(parts) == 1:
            a = b = float(parts[0])
            n = 1
        elif len(parts) == 3:
            a, b = float(parts[0]), float(parts[1])
            n_real = float(parts[2])
            if n_real != int(n_real):
                raise ValueError
            n = int(n_real)
        else:
            raise ValueError
    except ValueError:
        raise ValueError(form) from None
    if not (math.isfinite(a) and math.isfinite(b) and a > 0 and b > 0):
        raise ValueError(f"{option} = {raw!r}: A and B must be positive numbers [{unit}]")
    if b < a:
        raise ValueError(f"{option} = {raw!r}: B = {b:g} must be >= A = {a:g} [{unit}]")
    if not 1 <= n <= 1000:
        raise ValueError(f"{option} = {raw!r}: N = {n} must be in [1, 1000]")
    if n == 1 and b != a:
        raise ValueError(f"{option} = {raw!r}: N = 1 needs A = B")
    return np.linspace(a, b, n)


@dataclass(frozen=True)
class Scatter:
    """A scatter diagram: probabilities of occurrence over (Hm0, Te) cells.

    Attributes
    ----------
    path : str
    hm0, te, probability : numpy.ndarray, shape (n,)
        Cell centres [m], [s] and probabilities [-] (sum 1 within 1e-3).
    spectrum : str or None
        The spectrum its Te was converted for (a ``# spectrum = NAME`` header line).
    """

    path: str
    hm0: np.ndarray
    te: np.ndarray
    probability: np.ndarray
    spectrum: str | None = None


def read_scatter(path, option: str = "--scatter") -> Scatter:
    """Read a scatter-diagram CSV: ``#`` comment lines, a header naming the columns
    ``hm0_m``, ``te_s`` and ``probability`` (other columns ignored), one row per cell.

    Raises
    ------
    ValueError
        A missing file or column, an empty or non-numeric cell, a negative probability, a
        non-positive Hm0 or Te, a cell given twice, no rows, or probabilities whose sum is
        not 1 within 1e-3 (each message names the file, the line and the value).
    """
    path = Path(path)
    where = f"{option} {str(path)!r}"
    if not path.is_file():
        raise ValueError(f"{where}: no such file")
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{where}: cannot be read ({exc})") from None
    header = None
    spectrum = None
    rows = []
    for number, line in enumerate(lines, start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            body = stripped.lstrip("#").strip()
            if body.lower().startswith("spectrum") and "=" in body:
                spectrum = body.split("=", 1)[1].strip().strip('"').lower() or None
            continue
        if not stripped:
            continue
        cells = [c.strip() for c in stripped.split(",")]
        if header is None:
            header = cells
            missing = [c for c in ("hm0_m", "te_s", "probability") if c not in header]
            if missing:
                raise ValueError(f"{where}: line {number}: header {stripped!r} lacks the "
                                 f"column(s) {', '.join(missing)} (hm0_m, te_s, probability)")
            continue
        if len(cells) != len(header):
            raise ValueError(f"{where}: line {number}: {len(cells)} fields, the header has "
                             f"{len(header)}")
        values = {}
        for name in ("hm0_m", "te_s", "probability"):
            text = cells[header.index(name)]
            if not text:
                raise ValueError(f"{where}: line {number}: empty cell in column {name}")
            try:
                value = float(text)
            except ValueError:
                raise ValueError(f"{where}: line {number}: {name} = {text!r} is not a "
                                 "number") from None
            if not math.isfinite(value):
                raise ValueError(f"{where}: line {number}: {name} = {text!r} is not finite")
            values[name] = value
        if values["probability"] < 0:
            raise ValueError(f"{where}: line {number}: probability = "
                             f"{values['probability']:g} is negative")
        for name in ("hm0_m", "te_s"):
            if values[name] <= 0:
                raise ValueError(f"{where}: line {number}: {name} = {values[name]:g} must be "
                                 "> 0")
        rows.append((number, values["hm0_m"], values["te_s"], values["probability"]))
    if header is None or not rows:
        raise ValueError(f"{where}: no cells (a header hm0_m,te_s,probability and one row "
                         "per cell)")
    seen = {}
    for number, h, t, _ in rows:
        if (h, t) in seen:
            raise ValueError(f"{where}: line {number}: the cell Hm0 {h:g} m, Te {t:g} s is "
                             f"also on line {seen[(h, t)]}")
        seen[(h, t)] = number
    p = np.array([r[3] for r in rows])
    total = float(np.sum(p))
    if abs(total - 1.0) > 1e-3:
        raise ValueError(f"{where}: the probabilities sum to {total:.6g}, must be 1 within "
                         "1e-3")
    if spectrum is not None and spectrum not in SPECTRA:
        raise ValueError(f"{where}: spectrum = {spectrum!r}: must be one of "
                         f"{', '.join(SPECTRA)}")
    return Scatter(path=str(path), hm0=np.array([r[1] for r in rows]),
                   te=np.array([r[2] for r in rows]), probability=p, spectrum=spectrum)


# --- the job ------------------------------------------------------------------------------

@dataclass(frozen=True)
class MatrixJob:
    """Everything that determines the cells of a power matrix (hashed into `key`).

    Attributes
    ----------
    scenario : str
        Scenario file (absolute path: the workers read it).
    hm0, te : tuple of float
        Grid [m], [s].
    spectrum : str
        "jonswap" or "bretschneider".
    gamma : float
        Peak enhancement [-].
    seeds : tuple of int
        Phase seeds of the realisations.
    window : float
        Analysis window W per run (the realisation's repeat period) [s].
    rtol, atol : float
        CVODES tolerances.
    case_identity : str
        Hash of the device, the case and the BEM database.
    """

    scenario: str
    hm0: tuple
    te: tuple
    spectrum: str
    gamma: float
    seeds: tuple
    window: float
    rtol: float
    atol: float
    case_identity: str

    @property
    def key(self) -> str:
        """Hash of the job's cell recipe (a cell file with another key is recomputed)."""
        fields = asdict(self)
        fields.pop("hm0")
        fields.pop("te")
        fields.pop("seeds")
        fields["recipe"] = CELL_RECIPE
        return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:16]

    def tp(self, te: float) -> float:
        """Peak period of the spectrum of energy period ``te`` [s]."""
        from bagwec.timedomain.waves import spectrum_shape

        return te / spectrum_shape(self.gamma).te_over_tp

    def task(self, hm0: float, te: float, seed: int) -> dict:
        """The plain argument of `matrix_cell` for one run."""
        from bagwec.timedomain.waves import spectrum_shape

        shape = spectrum_shape(self.gamma)
        tp = te / shape.te_over_tp
        n = int(math.ceil(SAMPLES_PER_PERIOD * self.window / tp))
        dt = self.window / n
        transient = math.ceil(TRANSIENT_PERIODS * tp / dt) * dt  # whole output steps
        return {"key": self.key, "scenario": self.scenario, "hm0": float(hm0),
                "te": float(te), "seed": int(seed), "gamma": self.gamma,
                "hs_parameter": float(hm0) * shape.hs_factor, "tp": tp,
                "ramp": RAMP_PERIODS * tp, "transient": transient,
                "window": self.window, "dt": dt, "rtol": self.rtol,
                "atol": self.atol}


def cell_name(hm0: float, te: float, seed: int) -> str:
    """File name of one run's result in ``DIR/cells/``."""
    return f"hm0={float(hm0)!r}_te={float(te)!r}_seed={int(seed)}.json"


_CASES: dict = {}


def _case(scenario: str):
    """The assembled case of a scenario, once per process (workers keep it between tasks)."""
    from bagwec.workflow.case import assemble

    stamp = os.stat(scenario).st_mtime_ns
    cached = _CASES.get(scenario)
    if cached is None or cached[0] != stamp:
        _CASES[scenario] = (stamp, assemble(scenario))
    return _CASES[scenario][1]


def matrix_cell(task: dict) -> dict:
    """One run of a power matrix: seed ``task["seed"]`` in the cell (Hm0, Te).

    Never raises: an exception is the row ``status = "error: <type>: <message>"``.

    Returns
    -------
    dict
        The task's ``key``, ``hm0``, ``te``, ``seed`` and ``status`` ("ok", the validity
        limit's name, "integration_failure" or "error: ..."), ``limit_time_s``,
        ``power_W`` (mean PTO power over the window; None unless ok),
        ``max_abs_z_top_m``, ``max_abs_z_bottom_m``, ``max_tension_N`` (over the run, up
        to a stop), ``wall_time_s``.
    """
    from bagwec.workflow.distributed import one_thread

    one_thread()
    start = time.perf_counter()
    row = {"key": task["key"], "hm0": task["hm0"], "te": task["te"], "seed": task["seed"],
           "status": "error", "limit_time_s": None, "power_W": None,
           "max_abs_z_top_m": None, "max_abs_z_bottom_m": None, "max_tension_N": None}
    try:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(1):  # the same arithmetic in every process (BLAS threads)
            row.update(_run_cell(task, _case(task["scenario"])))
    except Exception as exc:  # a row of the matrix, the others go on
        row["status"] = f"error: {type(exc).__name__}: {exc}".splitlines()[0][:300]
    row["wall_time_s"] = time.perf_counter() - start
    return row


def _run_cell(task: dict, case) -> dict:
    """The simulation of `matrix_cell` (its numbers, not its bookkeeping)."""
    from bagwec.config.runspec import SeaState
    from bagwec.validation.analysis import window_indices
    from bagwec.workflow.simulate import simulate_case

    row = {}
    sea = SeaState(kind="jonswap", hs=task["hs_parameter"], tp=task["tp"],
                   gamma=task["gamma"], seed=task["seed"], ramp=task["ramp"])
    sim = simulate_case(case, sea, duration=task["transient"] + task["window"],
                        dt=task["dt"], rtol=task["rtol"], atol=task["atol"],
                        compiled=True, repeat_period=task["window"])
    ds = sim.dataset
    if ds.sizes["time"]:
        row.update(max_abs_z_top_m=float(np.max(np.abs(ds["z_top"].values))),
                   max_abs_z_bottom_m=float(np.max(np.abs(ds["z_bottom"].values))),
                   max_tension_N=float(np.max(ds["tension"].values)))
    if sim.status == "ok":
        power = ds["pto_power"].values[window_indices(ds["time"].values, task["window"])]
        row.update(status="ok", power_W=float(np.mean(power)))
    else:
        row.update(status=str(sim.limit), limit_time_s=sim.limit_time)
    return row


def lost_cell(task: dict, message: str) -> dict:
    """The row of a task whose worker process died."""
    return {"key": task["key"], "hm0": task["hm0"], "te": task["te"], "seed": task["seed"],
            "status": f"error: worker lost: {message}"[:300], "limit_time_s": None,
            "power_W": None, "max_abs_z_top_m": None, "max_abs_z_bottom_m": None,
            "max_tension_N": None, "wall_time_s": None}


# --- the whole matrix ---------------------------------------------------------------------

def characteristic_width(equilibrium) -> float:
    """B: the widest wetted diameter of the device at its mean equilibrium [m] (float
    waterplane, bag nodes, bottom cylinder), the length of the capture-width ratio."""
    device = equilibrium.device
    return 2.0 * max(float(equilibrium.waterplane_radius),
                     float(np.max(equilibrium.nodes_r)), float(device.cylinder.radius))


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _case_identity(case) -> str:
    parts = [repr(case.device), repr(case.case)]
    if case.database is not None:
        parts.append(str(case.database.content_hash))
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


@dataclass
class MatrixOutcome:
    """What `power_matrix` produced.

    Attributes
    ----------
    dataset : xarray.Dataset
        The matrix (``power_matrix.nc``).
    files : dict
        Name -> path written.
    summary : dict
        ``summary.json``: n_cells, n_ok, n_failed, n_errors, computed / reused runs,
        wall time, aep_MWh (with a scatter), ...
    """

    dataset: object
    files: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)


def power_matrix(scenario_path, *, hm0, te, out, spectrum: str = "jonswap",
                 gamma: float | None = None, seeds: int = 1, window: float | None = None,
                 rtol: float = None, atol: float = None, jobs: int = 1,
                 scheduler: str | None = None, local_cluster: int | None = None,
                 scatter=None, stream=sys.stderr, plots: bool = True) -> MatrixOutcome:
    """Compute (or resume) a power matrix and write its folder.

    Parameters
    ----------
    scenario_path : path
        Case file.
    hm0, te : array_like
        Grid of significant wave heights [m] and energy periods [s] (`parse_grid`).
    out : path
        Output folder.
    spectrum : {"jonswap", "bretschneider"}
    gamma : float, optional
        JONSWAP peak enhancement (default 3.3; not with "bretschneider").
    seeds : int
        Realisations per cell (seeds 1..K).
    window : float, optional
        Analysis window per run [s] (default the scenario's ``[run] window_s``).
    rtol, atol : float, optional
        CVODES tolerances (default `RTOL`, `ATOL`: the engine choice of
        ``benchmarks/bench_matrix_engine.py``).
    jobs, scheduler, local_cluster
        Executor (`bagwec.workflow.distributed.run_tasks`).
    scatter : path or Scatter, optional
        Scatter diagram for the annual energy (`read_scatter`).
    stream : file or None
        Progress bar and messages.
    plots : bool
        Write ``power_matrix.png``.

    Raises
    ------
    ValueError
        Bad options (named), a scatter file that fails `read_scatter`, a grid whose spectra
        hold less than `MIN_ENERGY_FRACTION` of their energy in the BEM database's
        frequency range, an unreachable Dask scheduler, a deflated case (no nonlinear
        model).
    """
    from bagwec.config.paths import writable_dir
    from bagwec.config.runspec import check_simulation, run_settings
    from bagwec.config.scenario import load_scenario
    from bagwec.timedomain.waves import energy_fraction
    from bagwec.workflow.case import assemble
    from bagwec.workflow.distributed import check_executor, check_scheduler

    if spectrum not in SPECTRA:
        raise ValueError(f"--spectrum = {spectrum!r}: must be one of {', '.join(SPECTRA)}")
    if SPECTRA[spectrum] is not None and gamma is not None and gamma != SPECTRA[spectrum]:
        raise ValueError(f"--gamma = {gamma!r}: the {spectrum} spectrum has gamma = "
                         f"{SPECTRA[spectrum]:g}; --gamma is for --spectrum jonswap")
    gamma = SPECTRA[spectrum] if SPECTRA[spectrum] is not None else (
        DEFAULT_GAMMA if gamma is None else gamma)
    if isinstance(gamma, bool) or not (isinstance(gamma, (int, float)) and 1.0 <= gamma <= 10):
        raise ValueError(f"--gamma = {gamma!r}: must be a number in [1, 10]")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= 1000:
        raise ValueError(f"--seeds = {seeds!r}: must be an integer in [1, 1000]")
    hm0 = np.asarray(hm0, dtype=float)
    te = np.asarray(te, dtype=float)
    check_executor(jobs, scheduler, local_cluster)
    if scheduler is not None:
        check_scheduler(scheduler)  # before the case is built
    if scatter is not None and not isinstance(scatter, Scatter):
        scatter = read_scatter(scatter)
    if scatter is not None:  # before any run: a site the grid does not cover at all
        on_grid = [_weights(np.sort(hm0), h) is not None and _weights(np.sort(te), t) is not None
                   for h, t, p in zip(scatter.hm0, scatter.te, scatter.probability) if p > 0]
        if not any(on_grid):
            raise ValueError(f"--scatter {scatter.path!r}: no cell with a probability lies on "
                             f"the grid Hm0 {hm0.min():g}..{hm0.max():g} m, Te {te.min():g}.."
                             f"{te.max():g} s (is the scatter diagram at the scale of the "
                             "scenario?)")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r}: is an existing file, not a folder")
    writable_dir(out, "--out")
    scenario = load_scenario(scenario_path)
    settings = run_settings(scenario)
    if window is None:
        window = settings.window
    rtol = RTOL if rtol is None else rtol
    atol = ATOL if atol is None else atol
    size = scenario.length_scale
    check_simulation(duration=window, dt=min(window, 0.5 * size**0.5), rtol=rtol, atol=atol,
                     option="--", length_scale=size)
    case = assemble(scenario)
    if not case.case.inflated:
        raise ValueError(f"{scenario.path}: case {case.name} is a deflated bag: no "
                         "nonlinear model, no power matrix")
    omega_range = _excitation_range(case)
    for t in te:
        share = energy_fraction(t, gamma, *omega_range)
        if share < MIN_ENERGY_FRACTION:
            raise ValueError(
                f"--te: Te = {t:g} s: only {100 * share:.1f} % of the {spectrum} spectrum's "
                f"energy lies in the BEM database's frequency range {omega_range[0]:.4g}.."
                f"{omega_range[1]:.4g} rad/s (at least {100 * MIN_ENERGY_FRACTION:g} % "
                "needed); choose energy periods inside it or a wider database")
    job = MatrixJob(scenario=str(Path(scenario_path).resolve()),
                    hm0=tuple(float(h) for h in hm0), te=tuple(float(t) for t in te),
                    spectrum=spectrum, gamma=float(gamma), seeds=tuple(range(1, seeds + 1)),
                    window=float(window), rtol=float(rtol), atol=float(atol),
                    case_identity=_case_identity(case))
    for t in te:  # every run's numbers, before any work
        task = job.task(float(hm0[0]), float(t), 1)
        check_simulation(duration=task["transient"] + window, dt=task["dt"], rtol=rtol,
                         atol=atol, option="--", length_scale=size)
    if scatter is not None and stream is not None and scatter.spectrum not in (None, spectrum):
        print(f"power-matrix: warning: {scatter.path} converts its periods to Te for the "
              f"{scatter.spectrum} spectrum, this matrix uses {spectrum}", file=stream)
    return _compute(job, case, out, jobs=jobs, scheduler=scheduler,
                    local_cluster=local_cluster, scatter=scatter, stream=stream, plots=plots,
                    omega_range=omega_range)


def _excitation_range(case) -> tuple[float, float]:
    """The frequency range [rad/s] of the excitation table the nonlinear model will use
    (`BagModel.excitation` maps the basis-mode table, same frequencies), read without
    building the model or its radiation fit, so that bad input fails fast."""
    if case.hydro == "bem":
        from bagwec.timedomain.excitation import ExcitationTable

        table = ExcitationTable.from_database(case.database.dataset)
    else:  # strip / synthetic: no fit behind them
        table = case.hydrodynamics.excitation
    return tuple(float(w) for w in table.omega_range)


def _lock(out: Path):
    from bagwec.workflow.folder import FolderLock

    return FolderLock(out)


def _compute(job: MatrixJob, case, out: Path, *, jobs, scheduler, local_cluster, scatter,
             stream, plots, omega_range) -> MatrixOutcome:
    from bagwec.workflow.distributed import executor_description, run_tasks

    start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        for name in FINAL_FILES:  # an earlier run's results go before any new work
            (out / name).unlink(missing_ok=True)
        cells_dir = out / "cells"
        cells_dir.mkdir(exist_ok=True)
        rows: dict = {}
        tasks = []
        for h in job.hm0:
            for t in job.te:
                for k in job.seeds:
                    path = cells_dir / cell_name(h, t, k)
                    row = _read_cell(path, job.key)
                    if row is not None:
                        rows[(h, t, k)] = row
                    else:
                        tasks.append(job.task(h, t, k))
        reused = len(rows)
        if stream is not None:
            print(f"power-matrix {Path(job.scenario).name}: {len(job.hm0)} x {len(job.te)} "
                  f"cells x {len(job.seeds)} seeds, window {job.window:g} s: {len(tasks)} "
                  f"runs to do ({reused} done earlier) on "
                  f"{executor_description(jobs, scheduler, local_cluster)} -> {out}",
                  file=stream, flush=True)
        bar = _bar(stream, len(rows) + len(tasks), reused)
        failures = [0]

        def done(index, row):
            _write_atomic(cells_dir / cell_name(row["hm0"], row["te"], row["seed"]),
                          dumps(row) + "\n")
            rows[(row["hm0"], row["te"], row["seed"])] = row
            failures[0] += row["status"] != "ok"
            if bar is not None:
                bar.set_postfix_str(f"not ok {failures[0]}", refresh=False)
                bar.update(1)

        try:
            run_tasks(matrix_cell, tasks, done, jobs=jobs, scheduler=scheduler,
                      local_cluster=local_cluster, on_error=lost_cell)
        finally:
            if bar is not None:
                bar.close()
        dataset = matrix_dataset(job, case, rows, omega_range)
        outcome = MatrixOutcome(dataset=dataset)
        _write_outputs(outcome, job, out, scatter, plots)
        status = dataset["status"].values
        runs = dataset["status_seed"].values
        outcome.summary.update({
            "complete": True, "scenario": job.scenario, "case": case.name,
            "spectrum": job.spectrum, "gamma": job.gamma, "n_cells": int(status.size),
            "n_ok": int(np.sum(status == "ok")),
            "n_failed": int(np.sum(status != "ok")),
            "n_errors": int(sum(str(s).startswith("error") for s in runs.ravel())),
            "n_runs": int(runs.size), "runs_computed": len(tasks), "runs_reused": reused,
            "window_s": job.window, "seeds": list(job.seeds),
            "executor": executor_description(jobs, scheduler, local_cluster),
            "wall_time_s": time.perf_counter() - start,
            "characteristic_width_m": float(dataset.attrs["characteristic_width_m"]),
            "files": {k: str(v) for k, v in outcome.files.items()}})
        if scatter is not None:
            outcome.summary.update(annual_energy(dataset, scatter, case))
        outcome.files["summary"] = out / "summary.json"
        outcome.summary["files"]["summary"] = str(out / "summary.json")
        _write_atomic(out / "summary.json", dumps(outcome.summary, indent=2) + "\n")
    return outcome


def _bar(stream, total, initial):
    if stream is None:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc="power matrix", unit="run", file=stream,
                dynamic_ncols=True)


def _read_cell(path: Path, key: str):
    if not path.is_file():
        return None
    try:
        row = json.loads(path.read_text())
    except (OSError, ValueError):
        return None  # a damaged file: computed again
    if not isinstance(row, dict) or row.get("key") != key:
        return None
    if str(row.get("status", "")).startswith("error"):
        return None  # an error is retried on a rerun
    return row


def _nan(x):
    return np.nan if x is None else float(x)


def matrix_dataset(job: MatrixJob, case, rows: dict, omega_range):
    """The `xarray.Dataset` of a power matrix from its runs (see the module docstring)."""
    import xarray as xr

    from bagwec.config.runspec import SeaState
    from bagwec.timedomain.waves import energy_flux, energy_fraction
    from bagwec.validation.analysis import linear_transfer
    from bagwec.workflow.simulate import sea_wave

    nh, nt, ns = len(job.hm0), len(job.te), len(job.seeds)
    power_seed = np.full((nh, nt, ns), np.nan)
    status_seed = np.empty((nh, nt, ns), dtype=object)
    top = np.full((nh, nt, ns), np.nan)
    bottom = np.full((nh, nt, ns), np.nan)
    tension = np.full((nh, nt, ns), np.nan)
    for i, h in enumerate(job.hm0):
        for j, t in enumerate(job.te):
            for k, seed in enumerate(job.seeds):
                row = rows[(h, t, seed)]
                status_seed[i, j, k] = row["status"]
                power_seed[i, j, k] = _nan(row["power_W"])
                top[i, j, k] = _nan(row["max_abs_z_top_m"])
                bottom[i, j, k] = _nan(row["max_abs_z_bottom_m"])
                tension[i, j, k] = _nan(row["max_tension_N"])
    status = np.empty((nh, nt), dtype=object)
    for i in range(nh):
        for j in range(nt):
            bad = [s for s in status_seed[i, j] if s != "ok"]
            status[i, j] = bad[0] if bad else "ok"
    ok = status == "ok"
    power = np.where(ok, np.mean(power_seed, axis=2), np.nan)
    if ns > 1:
        spread = np.where(ok, np.std(power_seed, axis=2, ddof=1), np.nan)
    else:
        spread = np.full((nh, nt), np.nan)
    # linear spectral mean power: the same components as the runs (seed-independent
    # amplitudes), per unit Hm0^2 for each Te, then scaled
    water = case.device.water
    linear = np.empty((nh, nt))
    flux = np.empty((nh, nt))
    tp = np.empty(nt)
    share = np.empty(nt)
    for j, t in enumerate(job.te):
        task = job.task(1.0, t, job.seeds[0])
        tp[j] = task["tp"]
        share[j] = energy_fraction(t, job.gamma, *omega_range)
        sea = SeaState(kind="jonswap", hs=task["hs_parameter"], tp=task["tp"],
                       gamma=job.gamma, seed=task["seed"], ramp=task["ramp"])
        wave = sea_wave(sea, repeat_period=job.window, omega_range=omega_range)
        transfer = linear_transfer(case.linear, wave.omega)
        unit_power = float(np.sum(np.asarray(wave.amplitude) ** 2 * transfer.power))
        unit_flux = energy_flux(1.0, t, job.gamma, water.depth, water.rho, water.g)
        for i, h in enumerate(job.hm0):
            linear[i, j] = unit_power * h**2
            flux[i, j] = unit_flux * h**2
    width = characteristic_width(case.equilibrium)
    dims, dims3 = ("hm0", "te"), ("hm0", "te", "seed")

    def var(dims_, values, units, long_name):
        return (dims_, values, {"units": units, "long_name": long_name})

    ds = xr.Dataset(
        {
            "power_linear": var(dims, linear, "W", "linear spectral mean power of the "
                                "frequency model, sum_k a_k^2 P(w_k) over the realisation's "
                                "components"),
            "power_nonlinear": var(dims, power, "W", "mean PTO power of the nonlinear model "
                                   "over the analysis window, mean over seeds (NaN unless "
                                   "status is ok)"),
            "power_nonlinear_std": var(dims, spread, "W", "seed-to-seed sample standard "
                                       "deviation of the mean power (ddof 1; NaN with one "
                                       "seed or unless status is ok)"),
            "power_nonlinear_seed": var(dims3, power_seed, "W", "mean PTO power of each seed's "
                                        "run (NaN if it stopped)"),
            "status": var(dims, status.astype(str), "", "ok, or the validity limit (or "
                          "integration_failure, error) that stopped a seed's run"),
            "status_seed": var(dims3, status_seed.astype(str), "", "status of each seed's run"),
            "max_abs_z_top": var(dims, _nanmax(top), "m", "largest |displacement| of the bag "
                                 "top over the seeds' runs"),
            "max_abs_z_bottom": var(dims, _nanmax(bottom), "m", "largest |displacement| of "
                                    "the bag bottom over the seeds' runs"),
            "max_tension": var(dims, _nanmax(tension), "N", "largest tension of the top "
                               "tendon element (sum over tendons) over the seeds' runs"),
            "energy_flux": var(dims, flux, "W/m", "omnidirectional wave energy flux rho g "
                               "int S c_g dw (finite depth)"),
            "capture_width": var(dims, power / flux, "m", "capture width P_nonlinear / J"),
            "capture_width_ratio": var(dims, power / flux / width, "1", "capture-width ratio "
                                       "P_nonlinear / (J B)"),
            "capture_width_ratio_linear": var(dims, linear / flux / width, "1",
                                              "capture-width ratio of the linear model "
                                              "P_linear / (J B)"),
            "tp": var(("te",), tp, "s", "peak period of the spectrum"),
            "energy_fraction": var(("te",), share, "1", "share of m0 inside the BEM "
                                   "database's frequency range (the realisation's band)"),
        },
        coords={"hm0": ("hm0", np.asarray(job.hm0), {"units": "m", "long_name":
                                                     "significant wave height 4 sqrt(m0)"}),
                "te": ("te", np.asarray(job.te), {"units": "s", "long_name":
                                                  "energy period m_-1 / m0"}),
                "seed": ("seed", np.asarray(job.seeds), {"units": "1", "long_name":
                                                         "phase seed"})})
    ds.attrs.update(scenario=job.scenario, case=case.name, spectrum=job.spectrum,
                    gamma=job.gamma, window_s=job.window,
                    transient_periods=TRANSIENT_PERIODS, ramp_periods=RAMP_PERIODS,
                    rtol=job.rtol, atol=job.atol, characteristic_width_m=width,
                    omega_min_rad_s=omega_range[0], omega_max_rad_s=omega_range[1],
                    engine="CVODES (compiled right-hand side), bagwec.workflow.simulate",
                    job_key=job.key, conventions="IEC TS 62600-100: Hm0 = 4 sqrt(m0), "
                    "Te = m_-1 / m0")
    return ds


def _nanmax(values):
    out = np.full(values.shape[:2], np.nan)
    finite = np.any(np.isfinite(values), axis=2)
    out[finite] = np.nanmax(values[finite], axis=-1)
    return out


def _write_outputs(outcome: MatrixOutcome, job: MatrixJob, out: Path, scatter, plots):
    ds = outcome.dataset
    tmp = out / f".power_matrix.nc.tmp-{os.getpid()}"
    ds.to_netcdf(tmp)
    os.replace(tmp, out / "power_matrix.nc")
    outcome.files["netcdf"] = out / "power_matrix.nc"
    _write_atomic(out / "power_matrix.md", matrix_markdown(ds) + "\n")
    outcome.files["markdown"] = out / "power_matrix.md"
    if plots:
        from bagwec.plotting.matrix import plot_power_matrix

        tmp = out / f".power_matrix.tmp-{os.getpid()}.png"
        plot_power_matrix(ds, tmp)
        os.replace(tmp, out / "power_matrix.png")
        outcome.files["heat_map"] = out / "power_matrix.png"


def matrix_markdown(ds) -> str:
    """The matrix as a markdown table, one row per cell."""
    def num(x, fmt=".4g"):
        return "-" if not np.isfinite(x) else format(float(x), fmt)

    lines = [f"Power matrix of case {ds.attrs['case']}: {ds.attrs['spectrum']} spectrum "
             f"(gamma {ds.attrs['gamma']:g}), {ds.sizes['seed']} seed(s) of "
             f"{ds.attrs['window_s']:g} s per cell, B = {ds.attrs['characteristic_width_m']:.4g}"
             " m.", "",
             "| Hm0 [m] | Te [s] | status | P linear [W] | P nonlinear [W] | std [W] | "
             "CWR [-] | max abs z top [m] | max abs z bottom [m] | max tension [N] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for i, h in enumerate(ds["hm0"].values):
        for j, t in enumerate(ds["te"].values):
            cell = ds.isel(hm0=i, te=j)
            lines.append(
                f"| {h:.4g} | {t:.4g} | {cell['status'].item()} | "
                f"{num(cell['power_linear'].item())} | {num(cell['power_nonlinear'].item())} "
                f"| {num(cell['power_nonlinear_std'].item())} | "
                f"{num(cell['capture_width_ratio'].item(), '.3f')} | "
                f"{num(cell['max_abs_z_top'].item())} | {num(cell['max_abs_z_bottom'].item())} "
                f"| {num(cell['max_tension'].item())} |")
    return "\n".join(lines)


# --- annual energy ------------------------------------------------------------------------

def _weights(axis: np.ndarray, x: float):
    """Bracketing indices and weights of x on a sorted axis, or None outside it."""
    if axis.size == 1:
        return [(0, 1.0)] if abs(x - axis[0]) <= 1e-9 * abs(axis[0]) else None
    if x < axis[0] * (1 - 1e-12) or x > axis[-1] * (1 + 1e-12):
        return None
    j = int(np.clip(np.searchsorted(axis, x) - 1, 0, axis.size - 2))
    w = float(np.clip((x - axis[j]) / (axis[j + 1] - axis[j]), 0.0, 1.0))
    return [(j, 1.0 - w), (j + 1, w)]


def _interpolate(grid_hm0, grid_te, values, hm0, te):
    """Bilinear interpolation of values (hm0, te) at the scatter's cells; NaN outside."""
    out = np.full(hm0.shape, np.nan)
    for n, (h, t) in enumerate(zip(hm0, te)):
        wh, wt = _weights(grid_hm0, h), _weights(grid_te, t)
        if wh is None or wt is None:
            continue
        out[n] = sum(a * b * values[i, j] for i, a in wh for j, b in wt)
    return out


def annual_energy(ds, scatter: Scatter, case) -> dict:
    """Annual energy of a matrix at a site (see the module docstring).

    AEP = 8766 h sum_n p_n P(Hm0_n, Te_n), P bilinear on the grid; cells of the scatter
    outside the grid, and the share of failing grid cells (status not ok, P = 0 there),
    produce nothing. Mean capture-width ratio = sum p P / (B sum p J), J of each scatter
    cell (`bagwec.timedomain.waves.energy_flux`).

    Returns
    -------
    dict
        ``aep_MWh`` (nonlinear), ``aep_linear_MWh``, ``mean_power_W``,
        ``mean_capture_width_ratio``, ``mean_capture_width_ratio_linear``,
        ``probability_outside_grid``, ``probability_failing`` (weight on failing cells),
        ``scatter`` (the file), ``scatter_cells``.

    Raises
    ------
    ValueError
        If no cell of the scatter lies on the grid.
    """
    from bagwec.timedomain.waves import energy_flux

    h_axis, t_axis = ds["hm0"].values, ds["te"].values
    ok = ds["status"].values == "ok"
    power = np.where(ok, ds["power_nonlinear"].values, 0.0)
    linear = ds["power_linear"].values
    p_nl = _interpolate(h_axis, t_axis, power, scatter.hm0, scatter.te)
    p_lin = _interpolate(h_axis, t_axis, linear, scatter.hm0, scatter.te)
    failing = _interpolate(h_axis, t_axis, (~ok).astype(float), scatter.hm0, scatter.te)
    inside = np.isfinite(p_nl)
    if not np.any(inside & (scatter.probability > 0)):
        raise ValueError(f"--scatter {scatter.path!r}: no cell with a probability lies on the "
                         f"grid Hm0 {h_axis.min():g}..{h_axis.max():g} m, Te "
                         f"{t_axis.min():g}..{t_axis.max():g} s (is the scatter diagram at "
                         "the scale of the scenario?)")
    p = scatter.probability
    water = case.device.water
    flux = np.array([energy_flux(h, t, float(ds.attrs["gamma"]), water.depth, water.rho,
                                 water.g) for h, t in zip(scatter.hm0, scatter.te)])
    mean_power = float(np.sum(p[inside] * p_nl[inside]))
    mean_linear = float(np.sum(p[inside] * p_lin[inside]))
    mean_flux = float(np.sum(p * flux))
    width = float(ds.attrs["characteristic_width_m"])
    return {"scatter": scatter.path, "scatter_cells": int(p.size),
            "aep_MWh": mean_power * HOURS_PER_YEAR / 1e6,
            "aep_linear_MWh": mean_linear * HOURS_PER_YEAR / 1e6,
            "mean_power_W": mean_power, "mean_power_linear_W": mean_linear,
            "mean_energy_flux_W_per_m": mean_flux,
            "mean_capture_width_ratio": mean_power / (mean_flux * width),
            "mean_capture_width_ratio_linear": mean_linear / (mean_flux * width),
            "probability_outside_grid": float(np.sum(p[~inside])),
            "probability_failing": float(np.sum(p[inside] * failing[inside]))}

"""One assembly of a case: `assemble(scenario)` gives every stage of the pipeline, once.

Every command (``bagwec statics``, ``hydro``, ``rao``, ``fit``, ``simulate``,
``export-fmu``, ``run``) and every analysis script builds its case here, so a case is put
together one way only::

    case = assemble("scenarios/case_M.toml")
    case.equilibrium          # statics: the case's mean equilibrium (bagwec.statics.chain)
    case.trajectory           # the S trajectory of the device (bagwec.statics.trajectory)
    case.database             # BEM database and where it came from (DatabaseRecord)
    case.linear               # linear frequency-domain model + coefficients (LinearCase)
    case.response             # RAOs, pressures, power, capture width (xarray Dataset)
    case.radiation_fit        # MIMO radiation state space (bagwec.timedomain.radiation)
    case.hydrodynamics        # A_inf, memory model and excitation on the basis modes
    case.nonlinear            # the CasADi model with its own excitation table (BagModel)

`CaseAssembly` is immutable: its inputs are frozen fields, and each stage is computed on
first use and then kept (``functools.cached_property``), so nothing is computed twice and
nothing that is not asked for is computed at all (``bagwec statics`` never touches the BEM).

Hydrodynamics (``hydro``): "bem" (the database + its radiation fit), "strip" (a crude added
mass without memory and a Froude-Krylov heave force: development without BEM) or
"synthetic" (strip A_inf with a made-up passive memory model and excitation: tests and quick
builds). Neither "strip" nor "synthetic" has a database, a linear model or a fit.

A ``[scale]`` scenario (a Froude-scaled prototype, `bagwec.config.scaling`) gets the
Froude-scaled copy of its model-scale case's database (`bagwec.hydro.bem.scaled_database`,
cached; origin "scaled"), unless a database file is given.

The database (hydro "bem"): the file given (``database=`` or the scenario's
``[run] database``, relative to the scenario file), else `bagwec.hydro.bem.load_or_compute`:
the cache, then the reference databases shipped in the package (by content hash), and only
then the BEM (minutes). `DatabaseRecord.origin` says which of "file", "cache", "reference",
"computed" it was.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

from bagwec.config.runspec import RADIATION_FITS
from bagwec.config.scenario import Scenario, ScenarioError, load_scenario

__all__ = ["assemble", "settings_database", "CaseAssembly", "DatabaseRecord", "LinearCase",
           "HYDRO_SOURCES", "DATABASE_ORIGINS"]

HYDRO_SOURCES = ("bem", "strip", "synthetic")
DATABASE_ORIGINS = ("file", "cache", "reference", "computed", "scaled")


@dataclass(frozen=True)
class DatabaseRecord:
    """A BEM database (paper convention) and where it came from.

    Attributes
    ----------
    dataset : xarray.Dataset
        A(w), B(w), X(w), A_inf on the basis modes, e^{+i w t} convention.
    origin : str
        "file" (given by the user), "cache", "reference" (shipped in the package),
        "computed" (BEM run now, then cached) or "scaled" (a Froude-scaled copy of the
        model-scale database of a ``[scale]`` scenario, cached; ``scaled_from`` says which).
    scaled_from : DatabaseRecord or None
        For "scaled": the model-scale database it was scaled from.
    path : Path
        The netCDF file.
    """

    dataset: object = field(repr=False)
    origin: str
    path: Path
    scaled_from: DatabaseRecord | None = None

    def __post_init__(self):
        if self.origin not in DATABASE_ORIGINS:
            raise ValueError(f"database origin = {self.origin!r}: must be one of "
                             f"{', '.join(DATABASE_ORIGINS)}")

    @property
    def content_hash(self) -> str:
        """The content hash of the BEM inputs stored in the file ('' if none)."""
        return str(self.dataset.attrs.get("content_hash", ""))

    @property
    def description(self) -> str:
        """One line for reports, e.g. ``reference database hydro_M.nc (content hash ...)``."""
        key = f" (content hash {self.content_hash[:12]})" if self.content_hash else ""
        if self.origin == "scaled":
            s = float(self.dataset.attrs.get("froude_length_ratio", 1.0))
            source = self.scaled_from.description if self.scaled_from else "?"
            return f"scaled from {source} (Froude 1:{s:g}), cached {self.path}{key}"
        what = {"file": "file", "cache": "cache", "reference": "reference database",
                "computed": "computed now (BEM), cached"}[self.origin]
        name = self.path.name if self.origin == "reference" else str(self.path)
        return f"{what} {name}{key}"


@dataclass(frozen=True)
class LinearCase:
    """The linear frequency-domain model of a case and its hydrodynamic coefficients.

    Attributes
    ----------
    model : bagwec.frequency.linear.LinearModel
        Y x = F in node coordinates (paper section 2b).
    coefficients : bagwec.frequency.linear.HydroCoefficients
        A(w), B(w), X(w) of the database on the model's modes.
    """

    model: object
    coefficients: object


@dataclass(frozen=True, kw_only=True)
class CaseAssembly:
    """The stages of one case, each computed once on first use (see the module docstring).

    Build it with `assemble`. Inputs (frozen):

    Attributes
    ----------
    scenario : Scenario
    hydro : str
        "bem", "strip" or "synthetic".
    database_file : Path or None
        A database file to use instead of the cache / reference lookup (hydro "bem").
    max_rel_error : float
        Kernel error target (Frobenius, over the wave band) of a radiation fit made on the
        kernel alone (a case without a linear model) [-]; with the response rows it is only
        reported (`FitReport.max_rel_error`).
    max_response_error : float
        Target of the radiation fit's response rows (`response_weights`: the first-order
        change of each output relative to its peak) [-].
    radiation_method : str
        The radiation fit, "spectral-factor" (`bagwec.timedomain.spectral.fit_database`,
        the default) or "common-pole" (`bagwec.timedomain.radiation.fit_database`); the
        scenario's ``[run] radiation_fit``.
    pto_law : str or None
        "linear" or "quadratic" (None: the device's).
    pto_quadratic : float
        Quadratic PTO coefficient K [Pa s2/m6] (quadratic law).
    progress : bool
        Progress bars on long stages (the BEM).
    """

    scenario: Scenario
    hydro: str = "bem"
    database_file: Path | None = None
    max_rel_error: float = 0.02
    max_response_error: float = 1.5e-3
    radiation_method: str = RADIATION_FITS[0]
    pto_law: str | None = None
    pto_quadratic: float = 0.0
    progress: bool = False

    def __post_init__(self):
        if not isinstance(self.scenario, Scenario):
            raise ValueError(f"scenario: {type(self.scenario).__name__}: must be a "
                             "bagwec.config.scenario.Scenario (use assemble(path))")
        if self.hydro not in HYDRO_SOURCES:
            raise ValueError(f"hydro = {self.hydro!r}: must be one of "
                             f"{', '.join(HYDRO_SOURCES)}")
        if self.database_file is not None:
            if self.hydro != "bem":
                raise ValueError(f"database = {str(self.database_file)!r}: only with hydro "
                                 f"'bem', not {self.hydro!r}")
            if not Path(self.database_file).is_file():
                raise ValueError(f"database = {str(self.database_file)!r}: no such file")
        if not 0 < self.max_rel_error < 1:
            raise ValueError(f"max_rel_error = {self.max_rel_error!r}: must be in (0, 1)")
        if not 0 < self.max_response_error < 1:
            raise ValueError(f"max_response_error = {self.max_response_error!r}: must be in "
                             "(0, 1)")
        if self.radiation_method not in RADIATION_FITS:
            raise ValueError(f"radiation_method = {self.radiation_method!r}: must be one of "
                             f"{', '.join(RADIATION_FITS)}")

    # --- identity ----------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The case name (``[case] name``)."""
        return self.scenario.name

    @property
    def device(self):
        """The device (`bagwec.config.device.Device`)."""
        return self.scenario.device

    @property
    def case(self):
        """The operating case (`bagwec.config.device.Case`)."""
        return self.scenario.case

    # --- statics -----------------------------------------------------------------------
    @functools.cached_property
    def equilibrium(self):
        """The case's mean equilibrium (`bagwec.statics.trajectory.solve_case`).

        Raises
        ------
        bagwec.statics.trajectory.BranchMismatchError
            (a ValueError) If the scenario's ``[case] branch`` is not the section of the S
            trajectory the mean bag volume lies on (naming the file and both sections).
        ScenarioError
            A bag volume outside the device's (naming the scenario file and the range).
        """
        from bagwec.statics.chain import BagVolumeError
        from bagwec.statics.trajectory import solve_case

        try:
            return solve_case(self.device, self.case, where=str(self.scenario.path))
        except BagVolumeError as exc:
            raise ScenarioError(f"{self.scenario.path}: {exc}") from None

    @functools.cached_property
    def trajectory(self):
        """The device's S trajectory (`bagwec.statics.trajectory.trajectory`)."""
        from bagwec.statics.trajectory import trajectory

        return trajectory(self.device)

    # --- hydrodynamics -----------------------------------------------------------------
    @functools.cached_property
    def database(self) -> DatabaseRecord | None:
        """The BEM database of the mean equilibrium (None for hydro "strip"/"synthetic")."""
        from bagwec.hydro import bem

        if self.hydro != "bem":
            return None
        self.equilibrium  # the database is of this equilibrium; checks [case] branch too
        if self.database_file is not None:
            path = Path(self.database_file)
            ds = bem.load_database(path)
            ds.attrs["database_path"] = str(path)
            return DatabaseRecord(dataset=ds, origin="file", path=path)
        scenario = self.scenario
        if scenario.model is not None:  # a prototype: the Froude-scaled model database
            model = CaseAssembly(scenario=scenario.model, hydro="bem", progress=self.progress)
            source = model.database
            ds = bem.scaled_database(source.dataset, self.equilibrium,
                                     length_ratio=scenario.scale.factor,
                                     density_ratio=scenario.device.water.rho
                                     / scenario.model.device.water.rho)
            return DatabaseRecord(dataset=ds, origin="scaled",
                                  path=Path(ds.attrs["database_path"]), scaled_from=source)
        ds = bem.load_or_compute(self.equilibrium, progress=self.progress)
        return DatabaseRecord(dataset=ds, origin=ds.attrs["database_origin"],
                              path=Path(ds.attrs["database_path"]))

    # --- frequency domain --------------------------------------------------------------
    @functools.cached_property
    def linear(self) -> LinearCase | None:
        """The linear model Y x = F with the database's coefficients (None without one)."""
        if self.database is None:
            return None
        from bagwec.frequency.linear import hydro_coefficients, linear_model

        model = linear_model(self.equilibrium, self.case)
        coefficients = hydro_coefficients(self.database.dataset, model.mode_names,
                                          equilibrium=self.equilibrium)
        return LinearCase(model=model, coefficients=coefficients)

    @functools.cached_property
    def response(self):
        """RAOs, pressures, power, capture width at the database frequencies (or None)."""
        if self.linear is None:
            return None
        from bagwec.frequency.response import response_dataset

        return response_dataset(self.linear.model, self.linear.coefficients)

    # --- time domain -------------------------------------------------------------------
    @functools.cached_property
    def radiation_fit(self):
        """The MIMO radiation state space of the database (None without one)."""
        if self.database is None:
            return None
        from dataclasses import replace

        from bagwec.timedomain.radiation import fit_database, froude_scale_fit

        if self.database.scaled_from is not None:
            # a prototype: the Froude image of the model's fit, exact by construction and
            # without a second fit (a refit of the scaled numbers agreed to 1e-4 of K only
            # while the QP was solved by SLSQP; to round-off since it is exact)
            model = self._model_assembly.radiation_fit
            scenario = self.scenario
            fit = froude_scale_fit(model, length_ratio=scenario.scale.factor,
                                   density_ratio=scenario.device.water.rho
                                   / scenario.model.device.water.rho)
            return replace(fit, dropped=model.dropped, response=self.response_weights)
        if self.radiation_method == "common-pole":
            return fit_database(self.database.dataset, max_rel_error=self.max_rel_error,
                                response=self.response_weights,
                                max_response_error=self.max_response_error)
        if self.response_weights is None:
            raise ValueError(f"radiation_fit = {self.radiation_method!r}: case {self.name} has "
                             "no linear model to take response rows from (the spectral-factor "
                             "fit is made on them); use common-pole")
        from bagwec.timedomain import spectral

        return spectral.fit_database(self.database.dataset, max_rel_error=self.max_rel_error,
                                     response=self.response_weights,
                                     max_response_error=self.max_response_error)

    @functools.cached_property
    def _model_assembly(self) -> CaseAssembly:
        """The model-scale case a ``[scale]`` scenario's database was scaled from."""
        return CaseAssembly(scenario=self.scenario.model, hydro="bem",
                            database_file=self.database.scaled_from.path,
                            max_rel_error=self.max_rel_error,
                            max_response_error=self.max_response_error,
                            radiation_method=self.radiation_method,
                            progress=self.progress)

    @functools.cached_property
    def response_weights(self):
        """What the responses see of the radiation kernel (`ResponseWeights`, or None).

        The first-order change of every output of the linear model per change of K(iw)
        (`bagwec.frequency.linear.response_sensitivity`: the case's PTO, the optimal one
        and the PTO shut), at the database frequencies of the fit's band: the radiation
        fit is made and judged on them.
        """
        if self.linear is None:
            return None
        from dataclasses import replace

        from bagwec.frequency.linear import response_sensitivity
        from bagwec.timedomain.radiation import ResponseWeights, wave_band

        if self.database.scaled_from is not None:
            # a prototype: its responses are the Froude image of the model's, and so are
            # its rows; taking the model's keeps the prototype's fit its exact image
            scenario = self.scenario
            model = self._model_assembly.response_weights
            s_len = scenario.scale.factor
            r_rho = scenario.device.water.rho / scenario.model.device.water.rho
            return replace(model, omega=model.omega / s_len**0.5,
                           left=model.left / (r_rho * s_len**2.5))
        omega = self.linear.coefficients.omega
        lo, hi = wave_band()
        band = omega[(omega >= lo * (1 - 1e-9)) & (omega <= hi * (1 + 1e-9))]
        w, left, right, labels = response_sensitivity(self.linear.model,
                                                      self.linear.coefficients, band)
        return ResponseWeights(omega=w, left=left, right=right,
                               dofs=tuple(self.linear.model.mode_names), labels=tuple(labels))

    @functools.cached_property
    def hydrodynamics(self):
        """A_inf, memory model and excitation table on the basis modes."""
        from bagwec.timedomain.hydrodynamics import Hydrodynamics

        if self.hydro == "strip":
            return Hydrodynamics.strip_estimate(self.equilibrium)
        if self.hydro == "synthetic":
            return Hydrodynamics.synthetic(self.equilibrium)
        return Hydrodynamics.from_database(self.database.dataset, fit=self.radiation_fit)

    @functools.cached_property
    def nonlinear(self):
        """The nonlinear CasADi model with its own excitation table (`BagModel`).

        Raises
        ------
        ValueError
            For a deflated bag (no air, no PTO: the model needs an inflated bag).
        """
        from bagwec.timedomain.model import build_model

        if not self.case.inflated:
            raise ValueError(f"case {self.name}: bag_volume = 0 (deflated bag, no air, no "
                             "PTO): the nonlinear model needs an inflated bag")
        return build_model(self.device, self.case, self.hydrodynamics,
                           equilibrium=self.equilibrium, pto_law=self.pto_law,
                           pto_quadratic=self.pto_quadratic)


def settings_database(scenario: Scenario, settings) -> Path | None:
    """The ``[run] database`` file of a scenario (relative to the scenario file), or None.

    Raises
    ------
    ValueError
        If the file named does not exist.
    """
    if settings.database is None:
        return None
    path = Path(settings.database)
    path = path if path.is_absolute() else Path(scenario.path).parent / path
    if not path.is_file():
        raise ValueError(f"{scenario.path}: run.database = {settings.database!r}: no such "
                         f"file {path}")
    return path


def assemble(scenario, *, hydro: str | None = None, database=None,
             max_rel_error: float = 0.02, max_response_error: float = 1.5e-3,
             radiation_method: str | None = None, pto_law: str | None = None,
             pto_quadratic: float = 0.0, progress: bool = False) -> CaseAssembly:
    """The case of a scenario, every stage computed on first use (`CaseAssembly`).

    Parameters
    ----------
    scenario : Scenario or path
        A loaded scenario or a scenario file.
    hydro : {"bem", "strip", "synthetic"}, optional
        Default: the scenario's ``[run] hydro`` (itself "bem" by default).
    database : path, optional
        A BEM database file; default the scenario's ``[run] database`` (relative to the
        scenario file), else the cache / the reference databases / the BEM.
    max_rel_error, max_response_error : float
        Targets of the radiation fit (`CaseAssembly`) [-].
    radiation_method : {"spectral-factor", "common-pole"}, optional
        The radiation fit; default the scenario's ``[run] radiation_fit``
        ("spectral-factor").
    pto_law, pto_quadratic
        PTO law of the nonlinear model (`bagwec.timedomain.model.build_model`).
    progress : bool
        Progress bars on the BEM.
    """
    from bagwec.config.runspec import run_settings

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    settings = run_settings(scenario)
    if hydro is None:
        hydro = settings.hydro
    if database is None and hydro == "bem":
        database = settings_database(scenario, settings)
    return CaseAssembly(scenario=scenario, hydro=hydro,
                        database_file=None if database is None else Path(database),
                        max_rel_error=max_rel_error, max_response_error=max_response_error,
                        radiation_method=(settings.radiation_fit if radiation_method is None
                                          else radiation_method),
                        pto_law=pto_law,
                        pto_quadratic=pto_quadratic, progress=progress)

"""The ``[sea]`` and ``[run]`` sections of a scenario file, validated for ``bagwec run``.

`bagwec.config.scenario.load_scenario` hands these two sections on untouched in
``Scenario.extras``; this module checks every key (unknown keys, types, ranges: a
`ScenarioError` naming the file, the key, the value and the allowed range) and turns them
into `SeaState` objects and one `RunSettings`.

``[sea]``::

    kind = "jonswap"        # "jonswap", "regular" or "calm"
    hs_m = 0.02             # jonswap: significant wave height [m]
    tp_s = 1.6              # jonswap: peak period [s]
    gamma = 3.3             # jonswap: peak enhancement [-]
    seed = 1                # jonswap: SplitMix64 phase seed
    amplitude_m = 0.005     # regular: amplitude [m]
    period_s = 1.4          # regular: period [s]
    ramp_s = 10.0           # half-cosine start-up ramp [s]

One key may hold a list instead of a number: a sweep (regular ``period_s`` or
``amplitude_m``; jonswap ``hs_m``, ``tp_s`` or ``seed``), one sea state per value.
Without ``[sea]`` the sea is a JONSWAP of Hs 0.02 m, Tp 1.6 s (small, linear regime).

A Froude-scaled scenario (``[scale] factor = S``, `bagwec.config.scaling`) gets every
default of both sections and every range Froude-scaled (`froude_spec`): lengths [m] x S,
times [s] x S^0.5 (e.g. the default sea Hs 0.02 S m, Tp 1.6 S^0.5 s; window 600 S^0.5 s);
the values written in its file are taken as they are, at full scale.

``[run]``::

    window_s = 600.0        # analysis window [s]: jonswap: one repeat period of the sea
    transient_s = 30.0      # discarded start (>= ramp_s) [s]
    dt_s = 0.05             # output interval [s]
    fmu = true              # export the FMU and run every sea state through it too
    hydro = "bem"           # "bem" (database + fit) or "strip" (no BEM; development only)
    database = "path.nc"    # BEM database (relative to the scenario file); default: the
                            # committed reference database of the case, else the cache
    radiation_fit = "spectral-factor"   # or "common-pole" (bagwec.timedomain.spectral:
                            # every retained entry of K within 5 %; radiation: a faster fit
                            # judged on the response rows, not entry by entry)
    rtol = 1e-6             # CVODES tolerances
    atol = 1e-9
    fmu_step_s = 0.01       # largest Co-Simulation step of the FMU [s] (ETD2RK; 0.025 s:
                            # -3.4 % power in a 5 cm regular wave at 1.4 s)
    linear_check_max_amplitude_m = 1.0   # grade nonlinear vs linear only up to this
                                          # amplitude (regular) or Hs/2 (jonswap) [m]
    tol_amplitude = 0.05    # relative tolerance on amplitudes, nonlinear vs linear [-]
    tol_phase_rad = 0.05    # tolerance on phases, nonlinear vs linear [rad]
    tol_power = 0.05        # relative tolerance on mean power, nonlinear vs linear [-]
    tol_spectrum = 0.05     # relative tolerance on response variances, nonlinear vs linear
    tol_fmu = 0.02          # relative tolerance FMU vs nonlinear (amplitudes, power) [-],
                            # and [rad] on phases
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from numbers import Integral, Real

from bagwec.config.scenario import ScenarioError

__all__ = ["SeaState", "RunSettings", "SEA_KEYS", "RUN_KEYS", "sea_states", "run_settings",
           "SEA_DEFAULTS", "DEFAULT_SEA", "SIMULATE_KEYS", "MAX_SAMPLES", "check_simulation",
           "froude_spec", "froude_default", "RADIATION_FITS"]

SEA_KINDS = ("jonswap", "regular", "calm")
#: key -> (kind, lower, upper, unit, meaning); lower/upper are inclusive bounds
SEA_KEYS = {
    "kind": ("str", None, None, "", 'sea kind: "jonswap", "regular" or "calm"'),
    "hs_m": ("real", 1e-5, 30.0, "m", "JONSWAP significant wave height"),
    "tp_s": ("real", 0.5, 30.0, "s", "JONSWAP peak period"),
    "gamma": ("real", 1.0, 10.0, "", "JONSWAP peak enhancement factor"),
    "seed": ("int", 0, 2**31 - 1, "", "SplitMix64 seed of the random phases"),
    "amplitude_m": ("real", 1e-6, 0.5, "m", "regular wave amplitude"),
    "period_s": ("real", 0.5, 10.0, "s", "regular wave period"),
    "ramp_s": ("real", 0.0, 600.0, "s", "half-cosine start-up ramp"),
}
SWEEP_KEYS = {"regular": ("period_s", "amplitude_m"), "jonswap": ("hs_m", "tp_s", "seed")}
KIND_KEYS = {"jonswap": ("hs_m", "tp_s", "gamma", "seed"),
             "regular": ("amplitude_m", "period_s"), "calm": ()}
RUN_KEYS = {
    "window_s": ("real", 1.0, 1e5, "s", "analysis window"),
    "transient_s": ("real", 0.0, 1e4, "s", "discarded start-up"),
    "dt_s": ("real", 1e-3, 0.5, "s", "output interval"),
    "fmu": ("bool", None, None, "", "export and run the FMU"),
    "hydro": ("str", None, None, "", 'hydrodynamics: "bem" or "strip"'),
    "database": ("str", None, None, "", "BEM database file"),
    "radiation_fit": ("str", None, None, "",
                      'radiation fit: "spectral-factor" or "common-pole"'),
    "rtol": ("real", 1e-12, 1e-2, "", "CVODES relative tolerance"),
    "atol": ("real", 1e-14, 1e-2, "", "CVODES absolute tolerance"),
    "fmu_step_s": ("real", 1e-5, 0.1, "s", "largest Co-Simulation step of the FMU"),
    "linear_check_max_amplitude_m": ("real", 0.0, 10.0, "m",
                                     "largest wave amplitude graded against the linear model"),
    "tol_amplitude": ("real", 1e-6, 1.0, "", "relative amplitude tolerance"),
    "tol_phase_rad": ("real", 1e-6, math.pi, "rad", "phase tolerance"),
    "tol_power": ("real", 1e-6, 1.0, "", "relative mean power tolerance"),
    "tol_spectrum": ("real", 1e-6, 1.0, "", "relative response variance tolerance"),
    "tol_fmu": ("real", 1e-6, 1.0, "", "FMU vs nonlinear tolerance"),
}
HYDRO_KINDS = ("bem", "strip")
#: Radiation fits of a case, the default first: `bagwec.timedomain.spectral.fit_database`
#: (the spectral factor) and `bagwec.timedomain.radiation.fit_database` (common poles).
RADIATION_FITS = ("spectral-factor", "common-pole")
#: The numbers of one time-domain run (``bagwec simulate``, `bagwec.workflow.simulate`):
#: key -> the spec of `RUN_KEYS` (kind, lower, upper, unit, meaning), inclusive bounds.
SIMULATE_KEYS = {
    "duration": ("real", 1e-3, 1e6, "s", "simulated time"),
    "dt": RUN_KEYS["dt_s"][:4] + ("output interval",),
    "rtol": RUN_KEYS["rtol"],
    "atol": RUN_KEYS["atol"],
}
#: Most output samples (duration / dt) of one run: its arrays stay below about 1 GB
#: (3 h at dt 0.01 s is 1.08e6).
MAX_SAMPLES = 2e6

#: The one table of sea defaults, used by every command (``bagwec run`` / ``simulate``, the
#: FMU's parameter start values): small waves of the model scale, in the linear regime.
#: Key -> (value, unit). ``ramp_s`` of a regular wave defaults to 5 periods instead.
SEA_DEFAULTS = {
    "kind": ("jonswap", ""),
    "hs_m": (0.02, "m"),
    "tp_s": (1.6, "s"),
    "gamma": (3.3, ""),
    "seed": (1, ""),
    "amplitude_m": (0.005, "m"),
    "period_s": (1.4, "s"),
    "ramp_s": (10.0, "s"),
}
#: The sea of a scenario without ``[sea]``.
DEFAULT_SEA = {key: SEA_DEFAULTS[key][0] for key in ("kind", "hs_m", "tp_s", "gamma", "seed")}


@dataclass(frozen=True, kw_only=True)
class SeaState:
    """One sea state of a run.

    Attributes
    ----------
    kind : str
        "jonswap", "regular" or "calm".
    hs, tp, gamma : float
        JONSWAP significant wave height [m], peak period [s], peak enhancement [-].
    seed : int
        Phase seed.
    amplitude, period : float
        Regular wave amplitude [m] and period [s].
    ramp : float
        Start-up ramp [s].
    length_scale : float
        Froude length scale of the scenario (1: the tank model): the ranges of the checks are
        Froude-scaled (`froude_spec`).
    """

    kind: str
    hs: float = 0.0
    tp: float = SEA_DEFAULTS["tp_s"][0]
    gamma: float = SEA_DEFAULTS["gamma"][0]
    seed: int = SEA_DEFAULTS["seed"][0]
    amplitude: float = 0.0
    period: float = SEA_DEFAULTS["period_s"][0]
    ramp: float = SEA_DEFAULTS["ramp_s"][0]
    length_scale: float = 1.0

    def __post_init__(self):
        if self.kind not in SEA_KINDS:
            raise ScenarioError(f"sea kind = {self.kind!r}: must be one of "
                                f"{', '.join(SEA_KINDS)}")
        fields = {"hs_m": "hs", "tp_s": "tp", "gamma": "gamma", "seed": "seed",
                  "amplitude_m": "amplitude", "period_s": "period"}
        for key in (*KIND_KEYS[self.kind], "ramp_s"):
            name = fields.get(key, "ramp")
            value = _check("sea", key, getattr(self, name),
                           froude_spec(SEA_KEYS[key], self.length_scale))
            object.__setattr__(self, name, value)

    @property
    def label(self) -> str:
        """Short description, e.g. ``JONSWAP Hs 0.02 m Tp 1.6 s seed 1``."""
        if self.kind == "jonswap":
            return (f"JONSWAP Hs {self.hs:g} m Tp {self.tp:g} s gamma {self.gamma:g} "
                    f"seed {self.seed}")
        if self.kind == "regular":
            return f"regular A {self.amplitude:g} m T {self.period:g} s"
        return "calm water"

    @property
    def amplitude_scale(self) -> float:
        """Amplitude (regular) or Hs / 2 (jonswap), 0 in calm water [m]."""
        return {"jonswap": self.hs / 2, "regular": self.amplitude}.get(self.kind, 0.0)


@dataclass(frozen=True, kw_only=True)
class RunSettings:
    """The validated ``[run]`` section (see the module docstring for meanings and units)."""

    window: float = 600.0
    transient: float = 30.0
    dt: float = 0.05
    fmu: bool = True
    hydro: str = "bem"
    database: str | None = None
    radiation_fit: str = RADIATION_FITS[0]
    rtol: float = 1e-6
    atol: float = 1e-9
    fmu_step: float = 0.01
    linear_check_max_amplitude: float = 1.0
    tol_amplitude: float = 0.05
    tol_phase: float = 0.05
    tol_power: float = 0.05
    tol_spectrum: float = 0.05
    tol_fmu: float = 0.02

    @property
    def duration(self) -> float:
        """Simulated time = transient + window [s]."""
        return self.transient + self.window

    def shortened(self, window: float = 40.0, transient: float = 12.0) -> RunSettings:
        """The same settings with a short window and transient (tests, quick looks)."""
        return replace(self, window=min(self.window, window),
                       transient=min(self.transient, transient))


_FIELD = {"window_s": "window", "transient_s": "transient", "dt_s": "dt",
          "fmu_step_s": "fmu_step", "tol_phase_rad": "tol_phase",
          "linear_check_max_amplitude_m": "linear_check_max_amplitude"}


def froude_spec(spec, length_scale: float):
    """A key spec (kind, lower, upper, unit, meaning) with its range Froude-scaled.

    Lengths (unit "m") x S, times (unit "s") x S^0.5; other units unchanged (S = 1: the spec).
    """
    kind, lo, hi, unit, meaning = spec
    factor = {"m": length_scale, "s": length_scale**0.5}.get(unit, 1.0)
    if factor == 1.0 or lo is None:
        return spec
    return (kind, lo * factor, hi * factor, unit, meaning)


def froude_default(value, unit: str, length_scale: float):
    """A default value Froude-scaled like `froude_spec` (lengths x S, times x S^0.5)."""
    factor = {"m": length_scale, "s": length_scale**0.5}.get(unit, 1.0)
    return value if factor == 1.0 else value * factor


def _check(where: str, key: str, value, spec):
    kind, lo, hi, unit, meaning = spec
    u = f" [{unit}]" if unit else ""
    if kind == "str":
        if not isinstance(value, str):
            raise ScenarioError(f"{where}.{key} = {value!r}: must be a string ({meaning})")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}.{key} = {value!r}: must be true or false ({meaning})")
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, Integral):
            raise ScenarioError(f"{where}.{key} = {value!r}: must be an integer ({meaning})")
    elif isinstance(value, bool) or not isinstance(value, Real):
        raise ScenarioError(f"{where}.{key} = {value!r}: must be a number{u} ({meaning})")
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ScenarioError(f"{where}.{key} = {value!r}: must be in [{lo:g}, {hi:g}]{u} "
                            f"({meaning})")
    return int(value) if kind == "int" else float(value)


def check_simulation(*, duration, dt, rtol, atol, option: str = "",
                     length_scale: float = 1.0) -> None:
    """Check the numbers of one time-domain run against `SIMULATE_KEYS` and `MAX_SAMPLES`.

    Parameters
    ----------
    duration, dt : float
        Simulated time and output interval [s].
    rtol, atol : float
        CVODES tolerances.
    option : str
        Prefix of the names in the messages: ``"--"`` for the command line's options.
    length_scale : float
        Froude length ratio S of the device to the tank model: the time ranges are
        Froude-scaled (`froude_spec`, times x S^0.5), as the scenario's own are.

    Raises
    ------
    ScenarioError
        ``"<option><name> = <value>: must be in [lo, hi] <unit> (<meaning>)"``.
    """
    values = {"duration": duration, "dt": dt, "rtol": rtol, "atol": atol}
    for key, value in values.items():
        kind, lo, hi, unit, meaning = froude_spec(SIMULATE_KEYS[key], length_scale)
        ok = (not isinstance(value, bool) and isinstance(value, Real)
              and math.isfinite(value) and lo <= value <= hi)
        if not ok:
            shown = f"{value:g}" if isinstance(value, Real) else repr(value)
            raise ScenarioError(f"{option}{key} = {shown}: must be a number in "
                                f"[{lo:g}, {hi:g}]{f' [{unit}]' if unit else ''} ({meaning})")
    samples = duration / dt
    if samples > MAX_SAMPLES:
        raise ScenarioError(f"{option}duration / {option}dt = {samples:.3g} output samples: must "
                            f"be <= {MAX_SAMPLES:g} (the run's arrays in memory); a larger "
                            f"{option}dt or a shorter {option}duration")


def _unknown(where: str, table: dict, allowed) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{where}: unknown key {key!r}; allowed: {', '.join(allowed)}")


def sea_states(scenario) -> list[SeaState]:
    """The sea states of a scenario's ``[sea]`` section (one per value of a swept key).

    Raises
    ------
    ScenarioError
        Unknown key, wrong type, value out of range, a key of another sea kind, more than one
        swept key, or an empty sweep list.
    """
    where = f"{scenario.path}: sea"
    size = getattr(scenario, "length_scale", 1.0)
    table = scenario.extras.get("sea", None)
    if table is None:
        table = {key: froude_default(value, SEA_DEFAULTS[key][1], size)
                 for key, value in DEFAULT_SEA.items()}
    _unknown(f"{scenario.path}: [sea]", table, SEA_KEYS)
    kind = _check(where, "kind", table.get("kind", "jonswap"), SEA_KEYS["kind"])
    if kind not in SEA_KINDS:
        raise ScenarioError(f"{where}.kind = {kind!r}: must be one of {', '.join(SEA_KINDS)}")
    for key in table:
        if key not in ("kind", "ramp_s", *KIND_KEYS[kind]):
            raise ScenarioError(f"{where}.{key}: not a key of a {kind!r} sea; allowed: "
                                f"{', '.join(('kind', 'ramp_s', *KIND_KEYS[kind]))}")
    swept = [k for k, v in table.items() if isinstance(v, list)]
    if len(swept) > 1:
        raise ScenarioError(f"{where}: {', '.join(swept)} are lists: sweep one key at a time")
    if swept and swept[0] not in SWEEP_KEYS.get(kind, ()):
        raise ScenarioError(f"{where}.{swept[0]}: cannot be swept in a {kind!r} sea; "
                            f"sweepable: {', '.join(SWEEP_KEYS.get(kind, ())) or 'none'}")
    values = table[swept[0]] if swept else [None]
    if not values:
        raise ScenarioError(f"{where}.{swept[0]} = []: a sweep needs at least one value")
    names = {"hs_m": "hs", "tp_s": "tp", "gamma": "gamma", "seed": "seed",
             "amplitude_m": "amplitude", "period_s": "period", "ramp_s": "ramp"}
    base = {}
    for key, value in table.items():
        if key in ("kind",) or key in swept:
            continue
        base[names[key]] = _check(where, key, value, froude_spec(SEA_KEYS[key], size))
    for key, name in names.items():  # the defaults of the table, Froude-scaled
        if key in KIND_KEYS[kind] and name not in base and key not in swept:
            base[name] = froude_default(SEA_DEFAULTS[key][0], SEA_DEFAULTS[key][1], size)
    if kind == "jonswap" and "ramp" not in base:
        base["ramp"] = froude_default(SEA_DEFAULTS["ramp_s"][0], "s", size)
    out = []
    for i, value in enumerate(values):
        fields = dict(base)
        if swept:
            fields[names[swept[0]]] = _check(where, f"{swept[0]}[{i}]", value,
                                             froude_spec(SEA_KEYS[swept[0]], size))
        if kind == "regular" and "ramp" not in fields:  # default: 5 periods
            fields["ramp"] = 5 * fields["period"]
        out.append(SeaState(kind=kind, length_scale=size, **fields))
    return out


def run_settings(scenario) -> RunSettings:
    """The validated ``[run]`` section of a scenario (defaults for missing keys).

    Raises
    ------
    ScenarioError
        Unknown key, wrong type, value out of range; ``transient_s`` shorter than a sea
        state's ramp; ``dt_s`` that does not divide ``window_s``.
    """
    where = f"{scenario.path}: run"
    table = scenario.extras.get("run", {})
    _unknown(f"{scenario.path}: [run]", table, RUN_KEYS)
    size = getattr(scenario, "length_scale", 1.0)
    values = {}
    if size != 1.0:  # a Froude-scaled scenario: the defaults in its units
        for key, spec in RUN_KEYS.items():
            name = _FIELD.get(key, key)
            if spec[3] in ("m", "s") and hasattr(RunSettings, name):
                values[name] = froude_default(getattr(RunSettings, name), spec[3], size)
    for key, value in table.items():
        values[_FIELD.get(key, key)] = _check(where, key, value, froude_spec(RUN_KEYS[key], size))
    if values.get("hydro", "bem") not in HYDRO_KINDS:
        raise ScenarioError(f"{where}.hydro = {values['hydro']!r}: must be one of "
                            f"{', '.join(HYDRO_KINDS)}")
    if values.get("radiation_fit", RADIATION_FITS[0]) not in RADIATION_FITS:
        raise ScenarioError(f"{where}.radiation_fit = {values['radiation_fit']!r}: must be one "
                            f"of {', '.join(RADIATION_FITS)}")
    settings = RunSettings(**values)
    steps = settings.window / settings.dt
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ScenarioError(f"{where}.window_s = {settings.window!r}: must be a whole number "
                            f"of dt_s = {settings.dt!r} [s]")
    for sea in sea_states(scenario):
        if sea.kind != "calm" and sea.ramp > settings.transient:
            raise ScenarioError(f"{where}.transient_s = {settings.transient!r}: must be >= the "
                                f"sea's ramp_s = {sea.ramp!r} [s] (the ramp is discarded)")
    return settings

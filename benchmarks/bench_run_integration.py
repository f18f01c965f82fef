"""The time-domain stage of ``bagwec run`` on the default scenario: compiled vs interpreted.

Runs the demo's sea (case M, JONSWAP Hs 0.02 m, Tp 1.6 s, seed 1, 630 s with the run's
tolerances and the FMU's realisation: repeat period = the 600 s window) three times with
`bagwec.workflow.simulate.simulate_case`: interpreted right-hand side, compiled with an
empty code cache (C generation + gcc included), compiled with the cache warm (what every
later run of the same model costs). Prints wall times, the ratios and the mean powers
(which must agree).

    .venv/bin/python benchmarks/bench_run_integration.py
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from bagwec.config.runspec import run_settings, sea_states
from bagwec.workflow.case import assemble
from bagwec.workflow.simulate import simulate_case

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    case = assemble(ROOT / "scenarios" / "default.toml")
    settings = run_settings(case.scenario)
    sea = sea_states(case.scenario)[0]
    case.nonlinear  # build outside the timings
    kw = dict(duration=settings.duration, dt=settings.dt, rtol=settings.rtol,
              atol=settings.atol, repeat_period=settings.window)
    rows = {}
    for label, compiled in (("interpreted", False), ("compiled, cold cache", True),
                            ("compiled, warm cache", True)):
        start = time.perf_counter()
        result = simulate_case(case, sea, compiled=compiled, **kw)
        rows[label] = (time.perf_counter() - start, result.summary()["mean_power_W"])
        if label == "interpreted":  # the next run starts from an empty code cache
            os.environ["BAGWEC_CACHE_DIR"] = tempfile.mkdtemp(prefix="bagwec_bench_")
            case = assemble(ROOT / "scenarios" / "default.toml")
            case.nonlinear
    print(f"{sea.label}, {settings.duration:g} s, rtol {settings.rtol:g}, "
          f"{case.nonlinear.n_x} states")
    base = rows["interpreted"][0]
    for label, (wall, power) in rows.items():
        print(f"  {label:22s} wall {wall:6.1f} s  ({base / wall:4.1f}x the interpreted speed)"
              f"  mean PTO power over the run {power:.6f} W")


if __name__ == "__main__":
    main()

"""Benchmark: the radiation state-space fit of cases U, M, L (target < 10 s each).

For each case (its committed BEM database, `tests/data` reference or the package's): the
fit made on the response rows (what `bagwec fit`, `simulate` and the FMU use) and, for
comparison, the fit judged on the kernel alone (``response=None``) and the spectral-factor
fit (`bagwec.timedomain.spectral.fit_database`; its time includes the
common-pole fit whose data and rows it takes). Prints CPU and wall
time (best of --repeat fits, the in-process cache off), order, subspace rank, states,
Frobenius error, the first-order response error the order was chosen on, and the exact
frequency-model errors with the fitted A and B (`fit_response_errors`, 200 periods).

Run:  .venv/bin/python benchmarks/bench_fit.py [--cases U,M,L] [--repeat 2]
"""

import argparse
import time
from pathlib import Path

import numpy as np

from bagwec.timedomain.radiation import fit_database
from bagwec.timedomain.spectral import fit_database as spectral_fit
from bagwec.validation.analysis import fit_response_errors
from bagwec.workflow.case import assemble

ROOT = Path(__file__).resolve().parents[1]


def database_for(case: str) -> Path:
    """The committed reference database of a case."""
    for folder in (ROOT / "src" / "bagwec" / "hydro" / "data", ROOT / "tests" / "data"):
        path = folder / f"hydro_{case}.nc"
        if path.is_file():
            return path
    raise SystemExit(f"no committed database hydro_{case}.nc")


def timed(fn, repeat):
    best_cpu = best_wall = float("inf")
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        best_cpu = min(best_cpu, time.process_time() - c0)
        best_wall = min(best_wall, time.perf_counter() - w0)
    return out, best_cpu, best_wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cases", default="U,M,L")
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    for case in args.cases.split(","):
        assembly = assemble(ROOT / "scenarios" / f"case_{case}.toml", hydro="bem",
                            database=database_for(case))
        ds = assembly.database.dataset
        rows = assembly.response_weights
        for label, response, method in (
                ("on the responses", rows, "common-pole"),
                ("on the kernel alone", None, "common-pole"),
                ("spectral factor", rows, "spectral-factor")):
            fitter = spectral_fit if method == "spectral-factor" else fit_database
            fit, cpu, wall = timed(lambda response=response, fitter=fitter: fitter(
                ds, response=response, cache=False),
                1 if method == "spectral-factor" else args.repeat)
            r = fit.report
            lo, hi = r.band
            errors = fit_response_errors(assembly.linear, fit, np.linspace(lo, hi, 200))
            outputs = max(v for k, v in errors.items() if k != "power")
            first = "" if r.response_error is None else (
                f", first-order rows {r.response_error:.3%}")
            entries = fit.entry_errors()
            kept = entries["error"][entries["retained"]] if entries["retained"] is not None \
                else entries["error"].ravel()
            target = "" if method == "spectral-factor" else " (target < 10 s)"
            print(f"case {case}, fit {label}: CPU {cpu:.2f} s, wall {wall:.2f} s{target}; "
                  f"worst retained entry {kept.max():.2%} of its own size; order {r.order}, "
                  f"subspace rank {r.subspace_rank}, "
                  f"{r.n_states} states; Frobenius max {r.max_rel_error:.4f}{first}; "
                  f"frequency model with the fitted A, B: outputs {outputs:.3%} of their "
                  f"peaks (target 0.2 %), power {errors['power']:.3%} (0.3 %); passivity "
                  f"margin {r.passivity_margin:.2g}", flush=True)


if __name__ == "__main__":
    main()

"""The controlled-WEC SSP in ecospy, libcosimpy and the fmpy master: agreement and power.

Builds the SSP of a case (`bagwec.workflow.cosim.export_ssp_case`, as ``bagwec export-ssp``:
BEM hydrodynamics by default) for each strategy in a regular wave, runs it in the three
engines (`bagwec.validation.cosim`) and prints, per strategy: the largest deviation of each
engine from the fmpy master of the same output sampling (libcosim reads outputs before the
inputs change, Ecos after), relative to each output's range; the samples where pto_control
is not the law of the previous sample's p1 - p2 (0 for a Jacobi master); the mean power
over the whole periods of the last 3/4 of the run with left and right samples; the wall
time of each engine.

    python scripts/cosim_agreement.py [--case M] [--amplitude 0.01] [--period 1.4]
        [--duration 30] [--hold 0.15] [--hydro bem|strip]

About 1 minute (two FMU exports of ~15 s, the runs ~1 s each).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


class _Law:
    """The sampled law (bagwec.fmu.controller) in pto_control units, for the check."""

    def __init__(self, p):
        self.on, self.special = p["on_control"], p["special_control"]
        self.n_hold = int(np.floor(p["hold_time"] / p["sample_interval"] + 0.5))
        self.reset()

    def reset(self):
        self.mode, self.n, self.s = 0, 0, 0

    def sample(self, dp):
        sign = (dp > 0) - (dp < 0)
        if self.mode == 0:
            if self.n_hold > 0 and self.s != 0 and dp != 0 and sign != self.s:
                self.mode, self.n = 1, self.n_hold
            if dp != 0:
                self.s = sign
        else:
            self.n -= 1
            if self.n == 0:
                self.mode, self.s = 0, sign
        return self.special if self.mode == 1 else self.on


def main(argv=None) -> int:
    from bagwec.config.runspec import SeaState
    from bagwec.validation import cosim
    from bagwec.workflow.case import assemble
    from bagwec.workflow.cosim import export_ssp_case

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="M")
    ap.add_argument("--amplitude", type=float, default=0.01)
    ap.add_argument("--period", type=float, default=1.4)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--hold", type=float, default=0.15)
    ap.add_argument("--hydro", choices=("bem", "strip"), default="bem")
    args = ap.parse_args(argv)
    root = Path(__file__).resolve().parents[1]
    case = assemble(root / "scenarios" / f"case_{args.case}.toml", hydro=args.hydro)
    sea = SeaState(kind="regular", amplitude=args.amplitude, period=args.period,
                   ramp=5 * args.period)
    print(f"case {args.case} ({args.hydro}), {sea.label}, {args.duration:g} s, "
          f"control interval 0.01 s")
    with tempfile.TemporaryDirectory() as tmp:
        for strategy, hold in (("constant", 0.0), ("latching", args.hold),
                               ("declutching", args.hold)):
            g_on = None if args.hydro == "bem" else case.nonlinear.defaults["pto_conductance"]
            ssp = Path(tmp) / f"{strategy}.ssp"
            info = export_ssp_case(case, ssp, sea=sea, strategy=strategy, hold_s=hold,
                                   duration=args.duration, g_on=g_on)
            runs, wall = {}, {}
            for engine in ("fmpy", "ecospy", "libcosimpy"):
                t0 = time.perf_counter()
                runs[engine] = cosim.run_engine(engine, ssp)
                wall[engine] = time.perf_counter() - t0
            runs["fmpy_right"] = cosim.run_fmpy(ssp, sampling="right")
            print(f"\n{strategy}: g_on {info.g_on_m3_per_s_Pa:.4g} m3/(s Pa), hold {hold:g} "
                  f"s, controller {info.controller_parameters}")
            for engine, ref in (("libcosimpy", "fmpy"), ("ecospy", "fmpy_right")):
                dev = {v: float(np.max(np.abs(runs[engine][v].values - runs[ref][v].values))
                                / np.ptp(runs[ref][v].values)) for v in runs[ref].data_vars
                       if np.ptp(runs[ref][v].values) > 0}
                bad = cosim.controller_consistent(runs[engine],
                                                  _Law(info.controller_parameters))
                print(f"  {engine:10s} vs {ref:10s}: largest deviation "
                      f"{max(dev.values()):.1e} ({max(dev, key=dev.get)}); law mismatches "
                      f"{bad}; wall {wall[engine]:.2f} s (fmpy {wall['fmpy']:.2f} s)")
            left = cosim.mean_power(runs["fmpy"], args.period)
            right = cosim.mean_power(runs["fmpy_right"], args.period)
            latched = float(np.mean(runs["fmpy"]["pto_control"].values
                                    != info.controller_parameters["on_control"]))
            print(f"  mean power {left:.5g} W (left samples), {right:.5g} W (right), "
                  f"special mode {latched:.1%} of the samples")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

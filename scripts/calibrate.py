"""Calibrate the unknown device dimensions and write scenarios/device.toml.

    .venv/bin/python scripts/calibrate.py [--dry-run] [--quick]

1. Fit the cone half-angle, the pipe length below the cone and the cylinder height (radius
   kept) to the six (volume, pressure) pairs of Tables 1-2 (`bagwec.statics.calibration.fit_tables`,
   residuals in metres of water at the tabulated volume).
2. The deflated heave natural period of the fitted device from a small BEM
   (`bagwec.hydro.bem.deflated_natural_period`, T = 2 pi sqrt((M + A33(w)) / C33)); it must lie
   within 1.17 +- 0.03 s (paper's prediction 1.17 s, measured 1.19 s).
3. For the record, a scan of fixed half-angles (tables refitted at each) shows the trade-off
   between the table fit and the period. The result is written to scenarios/device.toml
   (unless --dry-run) with the residuals in its header and in scenarios/calibration.json.

With the discrete model at the default N the table fit identifies the half-angle (the
residual grows from 0.2 mm to over 1 mm 2.5 degrees away), and the period varies only by
about 3 ms per degree, so the tables decide and the period is the check.

``--quick`` skips the trade-off scan (step 3) and implies ``--dry-run``: the best fit and
its period only, printed as JSON (a check that the calibration still closes, for tests).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from bagwec.config.scenario import dump_device_toml, load_device
from bagwec.hydro import bem as hydro
from bagwec.statics import calibration

ROOT = Path(__file__).resolve().parents[1]
TARGET_PERIOD = 1.17  # [s] paper, section 4c


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dry-run", action="store_true", help="do not write scenarios/")
    ap.add_argument("--angles-deg", default="38,42",
                    help="cone half-angles of the trade-off scan [deg]")
    ap.add_argument("--quick", action="store_true",
                    help="no trade-off scan; implies --dry-run (a quick check, tests)")
    args = ap.parse_args(argv)
    if args.quick:
        args.dry_run = True
    device = load_device(ROOT / "scenarios" / "device.toml")
    rows = []
    t0 = time.perf_counter()
    angles = [] if args.quick else [float(a) for a in args.angles_deg.split(",")]
    for deg in angles:
        fit = calibration.fit_tables(device, fixed={"cone_half_angle": math.radians(deg)})
        period, info = hydro.deflated_natural_period(fit.device)
        rows.append((deg, fit, period))
        print(f"alpha {deg:5.2f} deg: pipe_length {fit.parameters['pipe_length']:.4f} m, "
              f"cylinder height {fit.parameters['cylinder_height']:.4f} m "
              f"(volume {fit.device.cylinder.volume * 1e3:.3f} L), table max |dP| "
              f"{fit.max_abs_residual_m * 1e3:.3f} mm, deflated T {period:.4f} s "
              f"(A33 {np.interp(2 * math.pi / period, info['omegas'], info['a33']):.1f} kg)",
              flush=True)
    fit = calibration.fit_tables(device, free=("cone_half_angle", "pipe_length",
                                              "cylinder_height"))
    deg_star = math.degrees(fit.parameters["cone_half_angle"])
    period, _ = hydro.deflated_natural_period(fit.device)
    print(f"\nbest fit alpha {deg_star:.3f} deg: deflated T {period:.4f} s (target 1.17 +- 0.03)"
          ", table residuals [mm]: "
          + ", ".join(f"{c[0]} {r * 1e3:+.3f}" for c, r in zip(fit.cases, fit.residuals_m)))
    print(f"max |dP| {fit.max_abs_residual_m * 1e3:.3f} mm of water (limit 2 mm); "
          f"wall {time.perf_counter() - t0:.1f} s")
    if abs(period - TARGET_PERIOD) > 0.03 or fit.max_abs_residual_m > 0.002:
        raise SystemExit("calibration outside its tolerances: not written")
    result = {
        "cone_half_angle_deg": deg_star,
        "pipe_length_m": fit.parameters["pipe_length"],
        "cylinder_height_m": fit.parameters["cylinder_height"],
        "cylinder_radius_m": fit.device.cylinder.radius,
        "deflated_natural_period_s": period,
        "table_residuals_m": {c[0]: float(r) for c, r in zip(fit.cases, fit.residuals_m)},
        "max_abs_table_residual_m": fit.max_abs_residual_m,
        "scan": [{"cone_half_angle_deg": d, "max_abs_table_residual_m": f.max_abs_residual_m,
                  "deflated_natural_period_s": p} for d, f, p in rows],
        "command": "python scripts/calibrate.py",
    }
    if args.dry_run:
        print(json.dumps(result, indent=2))
        return
    header = (
        "Reference device: the model tested by Kurniawan et al. (paper section 3).\n"
        "Known from the paper: float mass 157 kg with the pipe, cylinder 21.6 kg, 12 tendons of\n"
        "0.58 m ending at radius 0.02 m, 3 m of fresh water, 220 L tanks, capillary PTO of about\n"
        "660 kPa s/m3 per open tube. NOT in the paper (the dimension figure is missing): cone\n"
        "half-angle, pipe length below the cone, cylinder height: CALIBRATED by\n"
        "`python scripts/calibrate.py` (Tables 1-2; deflated heave period checked):\n"
        f"  cone half-angle {deg_star:.3f} deg, deflated heave natural period {period:.4f} s,\n"
        f"  max |P_model - P_table| at the tabulated volumes {fit.max_abs_residual_m * 1e3:.3f}"
        " mm of water\n"
        "  (" + ", ".join(f"{c[0]} {r * 1e3:+.3f}" for c, r in zip(fit.cases, fit.residuals_m))
        + " mm).\n"
        "Cone height, pipe radius, cylinder radius, centre of gravity and the pipe/hose air\n"
        "volume are assumed (not identifiable from the paper's data).")
    (ROOT / "scenarios" / "device.toml").write_text(dump_device_toml(fit.device, header=header))
    (ROOT / "scenarios" / "calibration.json").write_text(json.dumps(result, indent=2) + "\n")
    print("wrote scenarios/device.toml and scenarios/calibration.json")


if __name__ == "__main__":
    main()

"""Print the README's validation results table from ``bagwec run`` / ``bagwec batch`` folders.

Reads ``summary.json`` of each run folder (or of a batch folder: a list of run summaries)
and prints one markdown row per sea state: validity, mean power (linear prediction,
nonlinear, FMU) and the largest errors of the validation table (nonlinear vs linear, FMU vs
nonlinear) with the verdict.

Usage::

    bagwec batch scenarios/sweep_M_rao.toml ... --jobs 2 --out runs/validation
    python scripts/validation_table.py runs/demo runs/validation
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bagwec.workflow.batch import verdict as batch_verdict


def _pct(x):
    return "-" if x is None else f"{100 * x:.2f} %"


def _rad(x):
    return "-" if x is None else f"{x:.4f}"


def _num(x):
    return "-" if x is None else f"{x:.4g}"


def summaries(folder: Path) -> list[dict]:
    """Run summaries of a run folder or a batch folder."""
    data = json.loads((folder / "summary.json").read_text())
    return data if isinstance(data, list) else [data]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    args = ap.parse_args(argv)
    print("| scenario | sea state | validity | P linear [W] | P nonlinear [W] | P FMU [W] | "
          "amplitude err | phase err [rad] | variance err | power err | FMU amplitude err | "
          "FMU phase err [rad] | FMU power err | verdict |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for folder in args.folders:
        for s in summaries(folder):
            name = Path(s["scenario"]).name
            if "error" in s:
                print(f"| {name} | - | error: {s['error'][:60]} |" + " - |" * 11)
                continue
            for sea in s["seas"]:
                status = sea["status"] if sea["limit"] is None else f"{sea['limit']}"
                verdict = batch_verdict(sea)
                if sea.get("max_error_nonlinear_rest") is not None:  # calm water
                    print(f"| {name} | {sea['sea']} | {status} | 0 | "
                          f"{_num(sea['mean_power_W'])} | {_num(sea['mean_power_fmu_W'])} | "
                          f"drift {sea['max_error_nonlinear_rest']:.1e} m | - | - | - | - | - "
                          f"| - | {verdict} |")
                    continue
                print(f"| {name} | {sea['sea']} | {status} | {_num(sea['mean_power_linear_W'])} "
                      f"| {_num(sea['mean_power_W'])} | {_num(sea['mean_power_fmu_W'])} | "
                      f"{_pct(sea.get('max_error_nonlinear_amplitude'))} | "
                      f"{_rad(sea.get('max_error_nonlinear_phase'))} | "
                      f"{_pct(sea.get('max_error_nonlinear_variance'))} | "
                      f"{_pct(sea.get('max_error_nonlinear_power'))} | "
                      f"{_pct(sea.get('max_error_fmu_amplitude'))} | "
                      f"{_rad(sea.get('max_error_fmu_phase'))} | "
                      f"{_pct(sea.get('max_error_fmu_power'))} | {verdict} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

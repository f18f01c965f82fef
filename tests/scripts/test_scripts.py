"""The analysis scripts of scenarios/ and scripts/, each run shortened in a subprocess.

Each test runs a script the way the README does (``python SCRIPT ... --quick``), with this
interpreter and the bagwec under test, from a scratch folder, and checks what the script
prints and writes: the rows of its table, its figures, the tolerances it reports.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import bagwec
from tests.conftest import REPO, SCENARIOS

pytestmark = pytest.mark.integration

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _run(argv, cwd: Path, timeout: float = 600.0) -> str:
    """Run ``python argv...`` with the bagwec of this session; its stdout (exit 0 required)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    src = str(Path(bagwec.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    proc = subprocess.run([sys.executable, *map(str, argv)], cwd=cwd, env=env, text=True,
                          capture_output=True, timeout=timeout)
    assert proc.returncode == 0, (f"{argv[0]} exited with {proc.returncode}:\n"
                                  f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    return proc.stdout


def run_script(script: Path, *args, cwd: Path) -> str:
    return _run([script, *args], cwd)


def run_bagwec(*args, cwd: Path) -> str:
    """The ``bagwec`` command line of this session's package."""
    return _run(["-c", "import sys; from bagwec.cli import main; sys.exit(main())", *args], cwd)


def assert_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG"
    assert len(data) > 10_000, f"{path.name}: only {len(data)} bytes"


# --- scenarios/paper_comparison.py ---------------------------------------------------------

PAPER_ROWS = [
    "phase shift period decreases U -> M -> L",
    "case U phase shift period [s]",
    "case U: float hardly moves (top RAO min) [s]",
    "deflated heave natural period [s] (predicted)",
    "rigid body, optimal PTO: peak CW / D_w",
    "case M 1+6, optimal PTO: peak CW / D_w",
    "case M 6+3, optimal PTO: peak CW / D_w",
    "case M 6+3, optimal PTO: max |cylinder - float| / A",
    *(f"{name}: CW peaks (CW/bound peaks), {pto} PTO" for name in ("M1", "M2", "M3")
      for pto in ("constant", "optimal")),
    *(f"{name}: {what}" for name in ("M1", "M2", "M3")
      for what in ("dampings (3, 9, 17, 45, 100) tubes with 2 CW peaks",
                   "main peak longer as damping falls")),
    "case of highest peak CW, M1..M3 and M (9 tubes / optimal)",
]


def _paper_table(stdout: str) -> dict[str, tuple[str, str, str]]:
    """The "Model vs paper" rows: quantity -> (paper, model, difference).

    The script prints f"{quantity:52s} {paper:>13s} {model:>8s}  {difference}".
    """
    lines = stdout.split("\nModel vs paper\n", 1)[1].split("\n\n", 1)[0].splitlines()
    assert lines[0].split() == ["quantity", "paper", "model", "difference"]
    table = {}
    for line in lines[1:]:
        quantity = next((q for q in PAPER_ROWS if line.startswith(q + " ")), None)
        assert quantity is not None, f"unexpected row: {line!r}"
        rest = line[max(len(quantity), 52):]
        paper, model, diff = rest[:14].strip(), rest[14:23].strip(), rest[23:].strip()
        table[quantity] = (paper, model, diff)
    return table


def test_paper_comparison_quick(tmp_path):
    """Every row of the model-vs-paper table, the paper's claims that hold, two figures."""
    plot = tmp_path / "paper.png"
    out = run_script(SCENARIOS / "paper_comparison.py", "--quick", "--plot", plot,
                     cwd=tmp_path)
    table = _paper_table(out)
    assert list(table) == PAPER_ROWS
    assert table["phase shift period decreases U -> M -> L"][1] == "yes"
    # the float of case U hardly moves at the phase shift, near 1.32 s (60 periods: 0.04 s
    # grid); the deflated period from the database needs no grid: 1.17 +- 0.03 s
    assert abs(float(table["case U phase shift period [s]"][1]) - 1.32) < 0.05
    assert abs(float(table["deflated heave natural period [s] (predicted)"][1]) - 1.17) <= 0.03
    for tanks in ("1+6", "6+3"):
        assert table[f"case M {tanks}, optimal PTO: peak CW / D_w"][2] == "agrees"
    for name in ("M1", "M2", "M3"):
        assert table[f"{name}: main peak longer as damping falls"][1] == "yes"
    assert_png(plot)
    assert_png(tmp_path / "paper_capture.png")
    assert f"figures: {plot} " in out


@pytest.mark.slow
def test_calibration_family_quick(tmp_path):
    """scripts/calibration_family.py --quick: the reference and 2 samples, a family file
    that `load_family` reads, the coarse-vs-full table, the capture-band figure."""
    from bagwec.workflow.family import load_family

    out_file, plot = tmp_path / "family.json", tmp_path / "family.png"
    out = run_script(REPO / "scripts" / "calibration_family.py", "--quick", "--out", out_file,
                     "--plot", plot, cwd=tmp_path)
    family = load_family(out_file)
    data = family.data
    assert data["samples"] == 2 and data["quick"] is True
    assert len(family.members) == 1 + data["members_accepted"]
    assert f"family: 2 samples, {data['members_accepted']} accepted" in out
    assert "phase-shift period decreases U -> M -> L" in out
    # the reference device is member 0; its deflated period on the coarse mesh within
    # 0.03 s of the full database's (0.2 ms at the family's own resolution)
    q = data["default"]
    assert abs(q["quantities_coarse"]["deflated_period_s"]
               - q["quantities_full"]["deflated_period_s"]) < 0.03
    bands = data["capture_bands"]["curves"]["M 1+6 optimal"]
    assert all(lo <= d <= hi for lo, d, hi in zip(bands["min_m"], bands["default_m"],
                                                   bands["max_m"]))
    assert_png(plot)


# --- scenarios/linear_vs_nonlinear.py ------------------------------------------------------

LVN_ROW = re.compile(r"^  A = +([0-9.]+) mm: float [0-9.]+ \(([-+0-9.]+)%\), cylinder [0-9.]+ "
                     r"\(([-+0-9.]+)%\), power [0-9.]+ W/m2 \(([-+0-9.]+)%\)$", re.M)


def test_linear_vs_nonlinear_quick(tmp_path):
    """1 and 2 mm waves at each case's peak period: the nonlinear model is linear there."""
    plot = tmp_path / "lvn.png"
    out = run_script(SCENARIOS / "linear_vs_nonlinear.py", plot, "--quick", cwd=tmp_path)
    cases = re.findall(r"^case (\w+): peak period ([0-9.]+) s", out, re.M)
    assert [name for name, _ in cases] == ["U", "M", "L"]
    assert all(0.8 <= float(period) <= 2.5 for _, period in cases)  # the searched range
    rows = LVN_ROW.findall(out)
    assert [float(amplitude) for amplitude, *_ in rows] == [1.0, 2.0] * 3
    for _, *errors in rows:  # float, cylinder, power vs linear: 2 % as in the 1 mm tests
        assert all(abs(float(e)) < 2.0 for e in errors), errors
    assert out.count("valid up to the largest amplitude tried, 2 mm") == 3
    assert_png(plot)


# --- scripts/fabric_damping_sweep.py -------------------------------------------------------

def test_fabric_damping_sweep_quick(tmp_path):
    """zeta 0.05 at 60 rad/s, 5 and 10 mm: one table row, power near the linear peak, and
    the fabric damping's share of the energy near its linear value (2.9e-4 at 1.4 s,
    tests/timedomain/test_integrate.py; up to +14 % at 10 mm: the fast modes' pumping)."""
    out = run_script(REPO / "scripts" / "fabric_damping_sweep.py", "--quick", cwd=tmp_path)
    period, p_lin = re.search(r"T = ([0-9.]+) s \(peak of the linear PTO power, ([0-9.]+) "
                              r"W/m2\)", out).groups()
    assert 1.3 < float(period) < 1.45
    rows = [line for line in out.splitlines() if line.startswith("| 0.05 |")]
    assert len(rows) == 1
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[:4] == ["0.05", "60", ">= 10", "none reached"]
    powers, shares = [float(c) for c in cells[4:6]], [float(c) for c in cells[6:8]]
    assert all(abs(p / float(p_lin) - 1) < 0.03 for p in powers), powers
    assert all(2.5e-4 < share < 4e-4 for share in shares), shares


# --- scripts/calibrate.py ------------------------------------------------------------------

def test_calibrate_quick(tmp_path):
    """The table fit closes within its tolerances and reproduces scenarios/calibration.json;
    --quick writes nothing."""
    device_toml = (SCENARIOS / "device.toml").read_bytes()
    out = run_script(REPO / "scripts" / "calibrate.py", "--quick", cwd=tmp_path)
    result = json.loads(out[out.index("\n{") + 1:])
    assert result["scan"] == []
    # the script's own acceptance: 2 mm of water at the tables, period 1.17 +- 0.03 s
    assert result["max_abs_table_residual_m"] < 0.002
    assert abs(result["deflated_natural_period_s"] - 1.17) <= 0.03
    committed = json.loads((SCENARIOS / "calibration.json").read_text())
    for key in ("cone_half_angle_deg", "pipe_length_m", "cylinder_height_m"):
        assert result[key] == pytest.approx(committed[key], rel=1e-6), key
    assert result["deflated_natural_period_s"] == pytest.approx(
        committed["deflated_natural_period_s"], abs=1e-3)
    assert (SCENARIOS / "device.toml").read_bytes() == device_toml


# --- scripts/validation_table.py -----------------------------------------------------------

def _cells(line: str) -> list[str]:
    assert line.startswith("| ") and line.endswith(" |"), line
    return [c.strip() for c in line[2:-2].split(" | ")]


def test_validation_table_of_run_and_batch_folders(tmp_path):
    """A batch folder of two short runs without FMU (calm water, the default sea): one
    markdown row per sea state, from a run folder and from the batch folder."""
    batch = tmp_path / "batch"
    run_bagwec("batch", SCENARIOS / "calm_M.toml", SCENARIOS / "default.toml", "--short",
               "--no-fmu", "--quiet", "--out", batch, cwd=tmp_path)
    out = run_script(REPO / "scripts" / "validation_table.py", batch / "calm_M", batch,
                     cwd=tmp_path)
    header, rule, *rows = out.splitlines()
    columns = _cells(header)
    assert len(columns) == 14 and columns[0] == "scenario" and columns[-1] == "verdict"
    assert _cells(rule) == ["---"] * 14
    cells = [_cells(row) for row in rows]
    assert [c[0] for c in cells] == ["calm_M.toml", "calm_M.toml", "default.toml"]
    assert all(len(c) == 14 for c in cells)
    assert cells[0] == cells[1]  # the run folder and its entry in the batch summary
    summaries = json.loads((batch / "summary.json").read_text())
    for c, summary in zip(cells[1:], summaries, strict=True):
        (sea,) = summary["seas"]
        assert (c[1], c[2], c[-1]) == (sea["sea"], "ok", "pass")
        assert c[4] == f"{sea['mean_power_W']:.4g}" and c[5] == "-"  # no FMU
    calm, default = cells[1], cells[2]
    assert calm[3] == "0" and calm[6].startswith("drift ")
    assert default[3] == f"{summaries[1]['seas'][0]['mean_power_linear_W']:.4g}"
    # graded errors of the default sea within the default [run] tolerances: 5 %, 0.05 rad
    assert all(v.endswith(" %") and float(v[:-2]) < 5.0 for v in (default[6], default[8],
                                                                  default[9]))
    assert float(default[7]) < 0.05


# --- scripts/statics_convergence.py --------------------------------------------------------

def test_statics_convergence_is_second_order(tmp_path):
    """The chain's pressure converges to the paper's 400 arc elements at second order in N
    (observed orders 1.99, 2.00, 2.01 for N = 8 -> 64), and the N = 16 error the calibration
    absorbs is the README's 0.93 mm of water."""
    out = run_script(REPO / "scripts" / "statics_convergence.py", cwd=tmp_path)
    rows = {int(line.split()[0]): line.split() for line in out.splitlines()
            if line.split() and line.split()[0].isdigit()}
    assert sorted(rows) == [8, 16, 32, 64]
    errors = [float(rows[n][2]) for n in (8, 16, 32, 64)]
    assert all(e > 0 for e in errors)
    for n in (16, 32, 64):
        assert float(rows[n][4]) == pytest.approx(2.0, abs=0.1), rows[n]
    assert errors[1] == pytest.approx(0.93, abs=0.01)


# --- scripts/scale_comparison.py -----------------------------------------------------------

def test_scale_comparison_linear(tmp_path):
    """Eq. 6 makes the prototype's linear response Froude-invariant to round-off; S^3 air
    volumes alone do not (power 165 % off, peak 8.26 s instead of 6.11 s at 1:20)."""
    out = run_script(REPO / "scripts" / "scale_comparison.py", cwd=tmp_path)
    model = re.search(r"peak power at T = ([\d.]+) s \(x sqrt\(S\) = ([\d.]+) s\)", out)
    assert model is not None, out
    table = {c[0]: c for c in (_cells(line) for line in out.splitlines()
                               if line.startswith("| paper eq. 6") or line.startswith("| S^3"))}
    eq6, cube = table["paper eq. 6"], table["S^3 alone"]
    deviations = [float(v.rstrip(" %")) for v in eq6[3:8]]
    assert max(deviations) < 1e-6  # per cent: 1e-8 relative (measured 1.2e-10 %)
    assert float(eq6[8]) == pytest.approx(float(model.group(2)), abs=0.01)
    assert float(cube[7].rstrip(" %")) > 50.0  # power
    assert float(cube[8]) > float(eq6[8]) + 1.0  # the peak moves to longer periods


# --- scripts/haskind_convergence.py --------------------------------------------------------

@pytest.mark.slow
def test_haskind_convergence_quick(tmp_path):
    """The evidence for `haskind_excitation`: doubling the mesh moves the float's damping B
    by 0.2-0.4 % and its Haskind damping c |X|^2 by 1.5-2.6 %, towards B (7 and 10 rad/s,
    3360 -> 13 248 panels): the damping is the converged side."""
    out = run_script(REPO / "scripts" / "haskind_convergence.py", "--quick", cwd=tmp_path)
    rows = [_cells(line) for line in out.splitlines()
            if line.startswith("| ") and line[2].isdigit()]
    assert [(r[0], r[1]) for r in rows] == [("7", "3360"), ("7", "13248"),
                                            ("10", "3360"), ("10", "13248")]
    for coarse, fine in (rows[0:2], rows[2:4]):
        b_c, h_c, b_f, h_f = (float(coarse[2]), float(coarse[3]),
                              float(fine[2]), float(fine[3]))
        moved_b, moved_h = abs(b_f / b_c - 1), abs(h_f / h_c - 1)
        assert moved_b < 0.006 and moved_h > 3 * moved_b, (coarse, fine)
        assert abs(h_f / b_f - 1) < abs(h_c / b_c - 1)  # the excitation moves towards B


# --- scripts/bem_tail.py -------------------------------------------------------------------

@pytest.mark.slow
def test_bem_tail_quick(tmp_path):
    """The damping beyond the BEM list: a mesh for 18 rad/s reproduces the README's fine-BEM
    values (198.3, 138.7 kg/s at 14 and 18 rad/s; measured 198.4, 139.7), the model's tail
    lies within 2.0 and 4.5 % of it, and K(0) with the model's tail is the README's 4.87 kN/m."""
    out = run_script(REPO / "scripts" / "bem_tail.py", "--quick", cwd=tmp_path)
    rows = [_cells(line) for line in out.splitlines()
            if line.startswith("| ") and line[2].isdigit()]
    fine = {float(r[0]): r for r in rows}
    assert sorted(fine) == [14.0, 18.0]
    for omega, readme in ((14.0, 198.3), (18.0, 138.7)):
        assert float(fine[omega][1]) == pytest.approx(readme, rel=0.015)
        assert abs(float(fine[omega][3].rstrip(" %"))) < 6.0  # the model's tail
    k0 = re.search(r"\| asymptotic c2/w\^2 \+ c4/w\^4 \(the model's\) \| ([\d.]+) \|", out)
    assert k0 is not None and float(k0.group(1)) == pytest.approx(4.87, abs=0.01)


# --- scripts/control_table.py --------------------------------------------------------------

@pytest.mark.slow
def test_control_table_quick(tmp_path):
    """Case M at T = 2 s, A = 1 cm, a coarse tuning: one table row, the JSON and the figure;
    constant is the reference (gain 1), tuned latching gains off resonance (1.65 in the
    README table), declutching never loses (its tuning contains free 0), every run valid,
    the linear model within 1 % of the nonlinear one (measured 0.2 %), below the bound."""
    figure = tmp_path / "control_power.png"
    out = run_script(REPO / "scripts" / "control_table.py", "--quick", "--out",
                     tmp_path / "table", "--figure", figure, cwd=tmp_path)
    rows = [_cells(line) for line in out.splitlines() if line.startswith("| M |")]
    assert len(rows) == 1 and rows[0][1] == "2"
    data = json.loads((tmp_path / "table" / "control_table.json").read_text())
    (row,) = data["rows"]
    assert row["constant"]["gain"] == 1.0
    assert row["latching"]["gain"] > 1.3
    assert row["declutching"]["gain"] > 0.99
    for strategy in ("constant", "latching", "declutching"):
        r = row[strategy]
        assert r["status"] == "ok" and r["reference_status"] == "ok"
        assert abs(r["linear_mean_power_W"] / r["mean_power_W"] - 1) < 0.01
        assert r["mean_power_W"] < row["bound_W"]
    assert rows[0][-1] == "ok"
    assert_png(figure)

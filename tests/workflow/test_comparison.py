"""`bagwec.workflow.comparison.paper_comparison` against the script it was taken out of.

``data/paper_comparison_quick_before_refactor.txt`` is the stdout of
``scenarios/paper_comparison.py --quick`` at commit 3bb5a0a (before the quantities moved to
`paper_comparison`), minus its figure line: the function must print the same report and the
same table, digit for digit, on the committed reference databases.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from bagwec.hydro import bem
from bagwec.workflow import comparison as cmp
from bagwec.workflow.case import assemble
from tests.conftest import SCENARIOS

BEFORE = Path(__file__).with_name("data") / "paper_comparison_quick_before_refactor.txt"


@pytest.fixture(scope="module")
def reference_cases():
    cases = {}
    for name in cmp.PAPER_CASES:
        path = SCENARIOS / ("deflated.toml" if name == "deflated" else f"case_{name}.toml")
        cases[name] = assemble(path, database=bem.reference_dir() / f"hydro_{name}.nc")
    return cases


@pytest.fixture(scope="module")
def comparison(reference_cases):
    lines = []
    result = cmp.paper_comparison(reference_cases.__getitem__, cmp.QUICK_PERIODS, out=lines.append)
    cmp.print_table(result.rows, out=lines.append)
    return result, lines


def test_same_report_as_the_script_before_the_refactor(comparison):
    result, lines = comparison
    text = "\n".join(lines).split("\n")
    statics = next(i for i, line in enumerate(text) if line.startswith("4. Statics"))
    del text[statics - 1:statics + 1]  # the one section the script did not have
    assert "\n".join(text) + "\n" == BEFORE.read_text()


def test_quantities_are_the_numbers_of_the_table(comparison):
    result, _ = comparison
    q = result.quantities
    rows = {r[0]: r for r in result.rows}
    assert f"{q['U_phase_shift_period_s']:.3f}" == rows["case U phase shift period [s]"][2]
    assert (f"{q['M_6+3_optimal_peak_cw_over_dw']:.1%}"
            == rows["case M 6+3, optimal PTO: peak CW / D_w"][2])
    assert f"{q['deflated_period_s']:.3f}" == rows[
        "deflated heave natural period [s] (predicted)"][2]
    for name in ("M1", "M2", "M3"):
        assert (f"{q[f'{name}_constant_cw_peaks']} ({q[f'{name}_constant_cw_over_bound_peaks']})"
                == rows[f"{name}: CW peaks (CW/bound peaks), constant PTO"][2])
    assert q["best_case_constant"] + "/" + q["best_case_optimal"] == rows[
        "case of highest peak CW, M1..M3 and M (9 tubes / optimal)"][2]


def test_m1_tangent_distance_matches_the_trajectory(reference_cases):
    """M1 against the upper vertical tangent that `bagwec trajectory` reports (README:
    P = 1.15534 m, V = 26.629 L) and its own table volume 26.522 L."""
    d = cmp.tangent_distance(reference_cases["M1"])
    assert d["tangent_pressure_m"] == pytest.approx(1.15534, abs=1e-5)
    assert d["tangent_volume_L"] == pytest.approx(26.629, abs=1e-3)
    assert d["volume_L"] == pytest.approx(26.629 - 26.522, abs=1e-3)
    assert 0 < d["pressure_mm"] < 1.0  # above the tangent pressure, on the middle section

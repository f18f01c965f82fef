"""``bagwec power-matrix`` (`bagwec.workflow.matrix`): grid and scatter input, the annual
energy arithmetic against MHKiT, and small matrices of case M (integration)."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from bagwec.config.device import Water
from bagwec.timedomain.waves import energy_flux, spectrum_shape
from bagwec.workflow.matrix import (
    HOURS_PER_YEAR,
    Scatter,
    annual_energy,
    parse_grid,
    power_matrix,
    read_scatter,
)
from tests.conftest import SCENARIOS

NORTH_ATLANTIC = SCENARIOS / "sites" / "north_atlantic_dnv.csv"


# --- input --------------------------------------------------------------------------------

def test_parse_grid():
    assert np.allclose(parse_grid("0.01:0.04:4", "--hm0", "m"), [0.01, 0.02, 0.03, 0.04])
    assert np.allclose(parse_grid("1.5", "--te", "s"), [1.5])


@pytest.mark.parametrize("text, match", [
    ("1:2", "must be A:B:N"), ("a:2:3", "must be A:B:N"), ("1:2:2.5", "must be A:B:N"),
    ("0:2:3", "positive"), ("2:1:3", "B = 1 must be >= A = 2"), ("1:2:0", "N = 0"),
    ("1:2:1", "N = 1 needs A = B"), ("nan:2:3", "positive")])
def test_parse_grid_rejects(text, match):
    with pytest.raises(ValueError, match=match):
        parse_grid(text, "--hm0", "m")


def _write(tmp_path, body, name="site.csv"):
    path = tmp_path / name
    path.write_text(body)
    return path


@pytest.mark.parametrize("body, match", [
    ("hm0_m,te_s,probability\n1,5,0.5\n2,6,0.4\n", r"sum to 0\.9, must be 1 within 1e-3"),
    ("hm0_m,te_s,probability\n1,5,1.2\n2,6,-0.2\n", r"line 3: probability = -0.2 is negative"),
    ("hm0_m,te_s,probability\n1,5,\n2,6,1\n", "line 2: empty cell in column probability"),
    ("hm0_m,te_s,probability\n1,,0.5\n2,6,0.5\n", "line 2: empty cell in column te_s"),
    ("hm0_m,te_s,probability\n1,5,x\n", "line 2: probability = 'x' is not a number"),
    ("hm0_m,probability\n1,1\n", "lacks the column"),
    ("# nothing\nhm0_m,te_s,probability\n", "no cells"),
    ("hm0_m,te_s,probability\n1,5,0.5\n1,5,0.5\n", "also on line 2"),
    ("hm0_m,te_s,probability\n0,5,1\n", "hm0_m = 0 must be > 0"),
])
def test_read_scatter_rejects(tmp_path, body, match):
    with pytest.raises(ValueError, match=match):
        read_scatter(_write(tmp_path, body))


def test_shipped_north_atlantic_scatter():
    """DNV-RP-C205's North Atlantic table: the probabilities sum to 1, the counts to
    100 000, and every te_s is the header's Tz -> Te factor of the Bretschneider spectrum
    (the factor integrated from the spectrum, within the 4 decimals written)."""
    scatter = read_scatter(NORTH_ATLANTIC)
    assert scatter.spectrum == "bretschneider"
    assert scatter.probability.sum() == pytest.approx(1.0, abs=1e-12)
    text = NORTH_ATLANTIC.read_text()
    rows = [line.split(",") for line in text.splitlines()
            if line and not line.startswith("#")][1:]
    assert sum(int(r[4]) for r in rows) == 100000
    shape = spectrum_shape(1.0)
    factor = shape.te_over_tp / shape.tz_over_tp
    assert f"Te = {factor:.6f} Tz" in text
    for r in rows:
        assert float(r[2]) == pytest.approx(factor * float(r[1]), abs=6e-5)
    # the most frequent class of the table: Hs 2 m, Tz 8.5 s (8022 of 100 000)
    best = np.argmax(scatter.probability)
    assert (scatter.hm0[best], float(rows[best][1])) == (2.0, 8.5)


# --- annual energy against MHKiT -------------------------------------------------------------

def _grid_dataset(hm0, te, power, status, width=10.0, gamma=1.0):
    ds = xr.Dataset({"power_nonlinear": (("hm0", "te"), power),
                     "power_linear": (("hm0", "te"), 1.1 * power),
                     "status": (("hm0", "te"), status)},
                    coords={"hm0": hm0, "te": te})
    ds.attrs.update(gamma=gamma, characteristic_width_m=width)
    return ds


def test_annual_energy_against_mhkit():
    """AEP = 8766 h sum p P and the capture widths P / J against MHKiT's
    wave.performance (capture_width, mean_annual_energy_production_matrix) on a grid that
    is the scatter's."""
    pd = pytest.importorskip("pandas")
    performance = pytest.importorskip("mhkit.wave.performance")
    hm0 = np.array([1.0, 2.0, 3.0])
    te = np.array([6.0, 8.0, 10.0, 12.0])
    rng = np.random.default_rng(3)
    power = rng.uniform(1e4, 3e5, (3, 4))
    p = rng.uniform(0, 1, (3, 4))
    p /= p.sum()
    ds = _grid_dataset(hm0, te, power, np.full((3, 4), "ok"))
    hh, tt = np.meshgrid(hm0, te, indexing="ij")
    scatter = Scatter(path="grid", hm0=hh.ravel(), te=tt.ravel(), probability=p.ravel())
    water = Water(rho=1025.0, g=9.81, depth=60.0)
    case = SimpleNamespace(device=SimpleNamespace(water=water))
    ours = annual_energy(ds, scatter, case)
    flux = np.array([[energy_flux(h, t, 1.0, 60.0, 1025.0, 9.81) for t in te] for h in hm0])
    cw = performance.capture_width(power.ravel(), flux.ravel(), to_pandas=False)
    cwm = pd.DataFrame(np.asarray(cw).reshape(3, 4), index=hm0, columns=te)
    jm = pd.DataFrame(flux, index=hm0, columns=te)
    freq = pd.DataFrame(p, index=hm0, columns=te)
    theirs_wh = float(performance.mean_annual_energy_production_matrix(cwm, jm, freq))
    assert ours["aep_MWh"] == pytest.approx(theirs_wh / 1e6, rel=1e-12)
    assert ours["aep_MWh"] == pytest.approx(np.sum(p * power) * HOURS_PER_YEAR / 1e6,
                                            rel=1e-12)
    assert np.allclose(np.asarray(cw).reshape(3, 4), power / flux, rtol=1e-12)
    mean_cwr = np.sum(p * power) / (np.sum(p * flux) * 10.0)
    assert ours["mean_capture_width_ratio"] == pytest.approx(mean_cwr, rel=1e-12)
    assert ours["probability_outside_grid"] == 0.0


def test_annual_energy_interpolates_and_counts_failing_and_outside_cells():
    hm0 = np.array([1.0, 3.0])
    te = np.array([6.0, 10.0])
    power = np.array([[1.0e4, 3.0e4], [5.0e4, np.nan]])
    status = np.array([["ok", "ok"], ["ok", "chord_ratio"]])
    ds = _grid_dataset(hm0, te, power, status)
    case = SimpleNamespace(device=SimpleNamespace(water=Water(depth=60.0)))
    scatter = Scatter(path="s", hm0=np.array([2.0, 1.0, 5.0]), te=np.array([8.0, 8.0, 8.0]),
                      probability=np.array([0.5, 0.3, 0.2]))
    out = annual_energy(ds, scatter, case)
    centre = 0.25 * (1e4 + 3e4 + 5e4 + 0.0)  # the failing corner produces nothing
    edge = 0.5 * (1e4 + 3e4)
    assert out["mean_power_W"] == pytest.approx(0.5 * centre + 0.3 * edge, rel=1e-12)
    assert out["probability_outside_grid"] == pytest.approx(0.2)
    assert out["probability_failing"] == pytest.approx(0.5 * 0.25)
    far = Scatter(path="far", hm0=np.array([9.0]), te=np.array([8.0]),
                  probability=np.array([1.0]))
    with pytest.raises(ValueError, match="no cell with a probability lies on the grid"):
        annual_energy(ds, far, case)


# --- small matrices of case M -------------------------------------------------------------

CASE_M = SCENARIOS / "case_M.toml"


@pytest.fixture(scope="module")
def small_matrix(tmp_path_factory):
    """2 x 2 cells x 2 seeds of 20 s, in 2 processes, with a model-scale scatter."""
    folder = tmp_path_factory.mktemp("matrix")
    scatter = folder / "tank.csv"
    scatter.write_text("# a tank 'site'\nhm0_m,te_s,probability\n0.01,1.0,0.25\n"
                       "0.015,1.2,0.5\n0.02,1.4,0.25\n")
    out = folder / "out"
    outcome = power_matrix(CASE_M, hm0=[0.01, 0.02], te=[1.0, 1.4], seeds=2, window=20.0,
                           jobs=2, out=out, scatter=scatter, stream=None)
    return outcome, out, scatter


@pytest.mark.integration
def test_small_matrix_files_units_and_physics(small_matrix):
    outcome, out, _ = small_matrix
    for name in ("power_matrix.nc", "power_matrix.md", "power_matrix.png", "summary.json"):
        assert (out / name).is_file()
    assert len(list((out / "cells").glob("*.json"))) == 8
    ds = xr.load_dataset(out / "power_matrix.nc")
    assert dict(ds.sizes) == {"hm0": 2, "te": 2, "seed": 2}
    for name in list(ds.data_vars) + list(ds.coords):
        assert "units" in ds[name].attrs, name
    assert ds["power_linear"].attrs["units"] == "W"
    assert set(ds["status"].values.ravel()) == {"ok"}
    # small seas: nonlinear = linear within 1 % (measured 0.03-0.1 %), and P ~ Hm0^2
    rel = np.abs(ds["power_nonlinear"] / ds["power_linear"] - 1).values
    assert np.all(rel < 0.01), rel
    ratio = (ds["power_linear"].isel(hm0=1) / ds["power_linear"].isel(hm0=0)).values
    assert np.allclose(ratio, 4.0, rtol=1e-12)
    assert np.all(ds["power_nonlinear_std"].values > 0)
    assert np.all(ds["max_tension"].values > 0)
    cwr = ds["capture_width"] / ds.attrs["characteristic_width_m"]
    assert np.allclose(cwr, ds["capture_width_ratio"], rtol=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["n_cells"] == 4 and summary["n_failed"] == 0
    # the scatter's corners sit on the grid, its middle cell in the middle of it
    p = ds["power_nonlinear"].values
    expected = 0.25 * p[0, 0] + 0.5 * 0.25 * p.sum() + 0.25 * p[1, 1]
    assert summary["aep_MWh"] == pytest.approx(expected * HOURS_PER_YEAR / 1e6, rel=1e-9)


@pytest.mark.integration
def test_rerun_resumes_and_is_identical(small_matrix, tmp_path):
    """A rerun reuses every cell file; a stopped run (cells removed) computes only the
    missing ones, in this process, and gives the pool's numbers bit for bit."""
    outcome, out, scatter = small_matrix
    first = xr.load_dataset(out / "power_matrix.nc")
    again = power_matrix(CASE_M, hm0=[0.01, 0.02], te=[1.0, 1.4], seeds=2, window=20.0,
                         out=out, scatter=scatter, stream=None)
    assert again.summary["runs_computed"] == 0 and again.summary["runs_reused"] == 8
    cells = sorted((out / "cells").glob("*.json"))
    for path in cells[::3]:
        path.unlink()
    (out / "summary.json").unlink()
    resumed = power_matrix(CASE_M, hm0=[0.01, 0.02], te=[1.0, 1.4], seeds=2, window=20.0,
                           out=out, scatter=scatter, stream=None)
    assert resumed.summary["runs_computed"] == len(cells[::3])
    second = xr.load_dataset(out / "power_matrix.nc")
    for name in ("power_nonlinear", "power_nonlinear_seed", "max_tension", "power_linear"):
        assert np.array_equal(first[name].values, second[name].values, equal_nan=True), name
    assert resumed.summary["aep_MWh"] == outcome.summary["aep_MWh"]


@pytest.mark.integration
def test_failing_cell_is_a_row(tmp_path):
    """A sea beyond the envelope stops its run: the cell's status names the limit, its
    nonlinear power is NaN, the heat map and the table still come out."""
    from bagwec.timedomain.model import LIMIT_NAMES

    outcome = power_matrix(CASE_M, hm0=[0.01, 0.3], te=[1.8], seeds=1, window=15.0,
                           out=tmp_path / "m", stream=None)
    ds = outcome.dataset
    assert ds["status"].values[0, 0] == "ok"
    assert ds["status"].values[1, 0] in LIMIT_NAMES  # measured: float_submerged
    assert math.isnan(float(ds["power_nonlinear"].values[1, 0]))
    assert np.isfinite(ds["power_linear"].values).all()
    assert outcome.summary["n_failed"] == 1 and outcome.summary["n_errors"] == 0
    assert ds["status"].values[1, 0] in (tmp_path / "m" / "power_matrix.md").read_text()


def test_grid_outside_the_database_range(tmp_path):
    with pytest.raises(ValueError, match=r"Te = 0.3 s: only .* % of the jonswap spectrum's "
                       r"energy lies in the BEM database's frequency range"):
        power_matrix(CASE_M, hm0=[0.01], te=[0.3, 1.0], window=10.0, out=tmp_path / "m",
                     stream=None)
    assert not (tmp_path / "m").exists()

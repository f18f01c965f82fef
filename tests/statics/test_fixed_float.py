"""Statics with the float fixed (bagwec.statics.fixed_float, paper figure 8).

The checks are independent of the reduced chain equations: the whole device's vertical
balance (Archimedes, the support takes what the float no longer balances), the hand-written
node loads of `bagwec.frequency.linear.static_node_residual` (another derivation of the
same forces), and the free device's equilibrium as the special case where the support force
is zero.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bagwec.config.device import FieldValueError
from bagwec.frequency.linear import static_node_residual
from bagwec.statics import chain
from bagwec.statics import fixed_float as ff
from tests.conftest import load_case


@pytest.fixture(scope="module")
def device():
    return load_case("M").device


@pytest.fixture(scope="module")
def deflation(device):
    return ff.fixed_float_trajectory(device, 1.0, n_points=12)


def test_bag_top_held_and_equations_solved(device, deflation):
    weight = device.float_body.mass * device.water.g
    assert np.all(np.diff(deflation.bag_volume) < 0)  # fullest first
    for s in deflation.states:
        eq = s.equilibrium
        assert eq.z_top == pytest.approx(-1.0, abs=1e-12)
        assert eq.draught == pytest.approx(1.0 - device.float_body.pipe_length, abs=1e-12)
        assert eq.residual < 1e-11 * weight
        assert abs(eq.nodes_r[-1] - device.bag.r_bottom) < 1e-12


def test_support_force_is_the_whole_device_balance(device, deflation):
    """Archimedes for the whole device: support (down) = rho g V_displaced - M g, with
    V_displaced = cone(d) + pipe + bag + cylinder. Not an equation the solver uses."""
    fb, cyl, water = device.float_body, device.cylinder, device.water
    for s in deflation.states:
        d = s.equilibrium.draught
        displaced = fb.cone_volume(d) + fb.pipe_volume + s.bag_volume + cyl.volume
        expected = water.rho_g * displaced - (fb.mass + cyl.mass) * water.g
        assert s.support_force == pytest.approx(expected, rel=1e-10, abs=1e-9)


def test_hand_written_node_loads_balance_except_the_float(device, deflation):
    """`static_node_residual` (the linear model's hand-derived loads and tensions): every
    basis coordinate in balance to round-off except the float heave, whose residual is the
    support's force."""
    weight = device.float_body.mass * device.water.g
    for s in deflation.states:
        res = static_node_residual(s.equilibrium)
        assert np.max(np.abs(res[1:])) < 1e-9 * weight
        # the net upward force on the float: what the support holds down
        assert res[0] == pytest.approx(s.support_force, rel=1e-9)


def test_free_equilibrium_is_the_zero_support_case(device):
    """Fix the float where the free device of case M floats: the same shape and pressure."""
    free = chain.solve_volume(device, 11.165e-3)
    top_depth = free.draught + device.float_body.pipe_length
    fixed = ff.solve_fixed_float(device, 11.165e-3, top_depth)
    assert abs(fixed.support_force) < 1e-9 * device.float_body.mass * device.water.g
    assert fixed.pressure == pytest.approx(free.pressure, rel=1e-10)
    assert np.max(np.abs(fixed.equilibrium.nodes_z - free.nodes_z)) < 1e-10
    assert np.max(np.abs(fixed.equilibrium.nodes_r - free.nodes_r)) < 1e-10


def test_deflation_range_and_line_force_at_rest(device, deflation):
    """The default ends: 0.5 L, and on the tight-bag section 0.05 m of water above the
    lower sections' largest pressure; the line force is zero at rest and odd to first
    order in the displacement."""
    rho_g = device.water.rho_g
    p = deflation.pressure / rho_g
    assert deflation.bag_volume[-1] == pytest.approx(0.5e-3)
    fine = ff.fixed_float_trajectory(device, 1.0, n_points=60)
    v, pf = fine.bag_volume, fine.pressure / rho_g
    low = pf[v < 15e-3].max()
    assert p[0] == pytest.approx(low + 0.05, abs=2e-3)  # the coarse max is below the true one
    s = deflation.states[4]
    v_rest = 0.002 + 4 * 0.220
    assert ff.cylinder_line_force(s, 0.0, v_rest) == pytest.approx(0.0, abs=1e-8)
    up, down = (ff.cylinder_line_force(s, dz, v_rest) for dz in (1e-4, -1e-4))
    assert up > 0 > down
    assert abs(up + down) < 5e-3 * up  # second order in dz: 1.4e-3 measured


@pytest.mark.parametrize("top_depth, words", [
    (0.3, "the float's cone must cut the water line"),  # float out of the water
    (1.2, "the float's cone must cut the water line"),  # float under it
    (math.nan, "a finite number"),
])
def test_bad_top_depth(device, top_depth, words):
    with pytest.raises(FieldValueError, match="fixed_float.top_depth") as info:
        ff.fixed_draught(device, top_depth)
    assert words in str(info.value)
    if math.isfinite(top_depth):
        assert "in (0.3602, 1.11) [m]" in str(info.value)


def test_top_depth_that_puts_the_bag_on_the_floor(device):
    shallow = dataclasses.replace(device, water=dataclasses.replace(device.water, depth=1.5))
    with pytest.raises(FieldValueError, match="cylinder must stay off the seabed"):
        ff.fixed_draught(shallow, 1.0)
    with pytest.raises(FieldValueError, match="fixed_float.bag_volume"):
        ff.solve_fixed_float(device, -1e-3)
    with pytest.raises(FieldValueError, match="fixed_float.n_points"):
        ff.fixed_float_trajectory(device, n_points=2)


def test_the_fixed_float_statics_ignore_the_float_geometry(device):
    """With the bag top held at the same depth, the cone angle and the pipe length enter
    only the support force: the bag's shape and pressure are the same (the free device's
    are not: its draught moves)."""
    other = dataclasses.replace(device, float_body=dataclasses.replace(
        device.float_body, cone_half_angle=math.radians(36.0), pipe_length=0.30))
    a = ff.solve_fixed_float(device, 20e-3, 1.0)
    b = ff.solve_fixed_float(other, 20e-3, 1.0)
    assert np.max(np.abs(a.equilibrium.nodes_z - b.equilibrium.nodes_z)) < 1e-11
    assert np.max(np.abs(a.equilibrium.nodes_r - b.equilibrium.nodes_r)) < 1e-11
    assert a.pressure == pytest.approx(b.pressure, rel=1e-12)
    assert abs(a.support_force - b.support_force) > 10.0
    free_a, free_b = chain.solve_volume(device, 20e-3), chain.solve_volume(other, 20e-3)
    assert abs(free_a.pressure - free_b.pressure) > 1e-3 * free_a.pressure

"""Meshes and basis modes: volumes, waterplane areas, normals, panel counts, hat functions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bagwec.hydro import mesh as bm
from bagwec.hydro import modes as bmodes
from bagwec.statics.chain import basis_mode_names

N_SECTORS = 48


def arc_nodes(device, draught, chord=0.4):
    """Bag nodes on a circular arc of the tendon length between r_top ends (a bulging bag)."""
    from scipy.optimize import brentq

    bag = device.bag
    length, n = bag.tendon_length, bag.n_elements
    half = brentq(lambda t: math.sin(t) / t - chord / length, 1e-6, math.pi - 1e-6)
    radius = length / (2 * half)
    z_top = -draught - device.float_body.pipe_length
    phi = half - 2 * half * np.arange(n + 1) / n
    r = bag.r_top - radius * math.cos(half) + radius * np.cos(phi)
    z = z_top - chord / 2 + radius * np.sin(phi)
    r[0] = r[-1] = bag.r_top
    z[0] = z_top
    return r, z


def tube_nodes(device, draught):
    """Deflated bag: vertical straight line at r_top from the pipe bottom."""
    bag = device.bag
    z_top = -draught - device.float_body.pipe_length
    return (np.full(bag.n_elements + 1, bag.r_top),
            z_top - np.linspace(0, bag.tendon_length, bag.n_elements + 1))


def exact_volume(device, draught, r, z):
    """Cone to the waterline + pipe (union with the cone) + bag frusta + cylinder [m3]."""
    fb, cyl = device.float_body, device.cylinder
    ta, rp = fb.tan_alpha, fb.pipe_radius
    v_float = (math.pi / 3 * ta**2 * draught**3 + math.pi * rp**2 * fb.pipe_length
               + 2 / 3 * math.pi * rp**3 / ta)
    h = z[:-1] - z[1:]
    v_bag = np.sum(math.pi * h / 3 * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2))
    return v_float + v_bag + math.pi * cyl.radius**2 * cyl.height


@pytest.fixture(params=["arc", "tube"])
def geometry(request, reference_device):
    draught = 0.6
    nodes = (arc_nodes if request.param == "arc" else tube_nodes)(reference_device, draught)
    meshes = bm.device_meshes(reference_device, *nodes, draught, n_sectors=N_SECTORS)
    return reference_device, draught, nodes, meshes


def test_volume_by_divergence_theorem(geometry):
    device, draught, (r, z), meshes = geometry
    volume = bm.enclosed_volume(meshes.float, meshes.bag, meshes.cylinder)
    expected = exact_volume(device, draught, r, z) * bm.sector_area_factor(N_SECTORS)
    assert volume == pytest.approx(expected, rel=1e-12)
    # the same volume from F = (x, 0, 0): closes only with outward normals everywhere
    hull = meshes.hull()
    v_x = np.sum(hull.faces_centers[:, 0] * hull.faces_normals[:, 0] * hull.faces_areas)
    assert v_x == pytest.approx(expected, rel=1e-9)


def test_waterplane_area_and_closure(geometry):
    device, draught, _, meshes = geometry
    factor = bm.sector_area_factor(N_SECTORS)
    area = math.pi * (draught * device.float_body.tan_alpha) ** 2
    assert np.sum(meshes.lid.faces_areas) == pytest.approx(area * factor, rel=1e-12)
    assert np.all(meshes.lid.faces_normals[:, 2] < -0.999)  # lid normal down
    # closed surface: sum of n dA over the wetted hull = -(waterplane area) e_z
    hull = meshes.hull()
    total = np.sum(hull.faces_normals * hull.faces_areas[:, None], axis=0)
    assert np.allclose(total, [0, 0, -area * factor], atol=1e-12 * area)
    top = meshes.float.vertices[np.abs(meshes.float.vertices[:, 2]) < 1e-12]
    assert np.allclose(np.hypot(top[:, 0], top[:, 1]), draught * device.float_body.tan_alpha)


def test_normals_point_out_of_the_bag(geometry):
    _, _, (r, z), meshes = geometry
    bag = meshes.bag
    seg = np.asarray(bag.faces_metadata["segment"])
    c = bag.faces_centers
    e_r = c[:, :2] / np.hypot(c[:, 0], c[:, 1])[:, None]
    n_r = np.einsum("ij,ij->i", bag.faces_normals[:, :2], e_r)
    n_z = bag.faces_normals[:, 2]
    dr, dz = np.diff(r)[seg], np.diff(z)[seg]
    out = (-dz * n_r + dr * n_z) / np.hypot(dr, dz)
    assert np.all(out > 0.99)


def test_panel_counts(reference_device):
    draught, ppe, size = 0.6, 3, 0.05
    r, z = arc_nodes(reference_device, draught)
    meshes = bm.device_meshes(reference_device, r, z, draught, n_sectors=N_SECTORS,
                              panel_size=size, panels_per_element=ppe)
    n = reference_device.bag.n_elements
    assert meshes.bag.nb_faces == n * ppe * N_SECTORS
    fr, fz = bm.float_profile(draught=draught, tan_alpha=reference_device.float_body.tan_alpha,
                              cone_height=reference_device.float_body.cone_height,
                              pipe_length=reference_device.float_body.pipe_length,
                              pipe_radius=reference_device.float_body.pipe_radius,
                              r_top=r[0])
    lengths = np.hypot(np.diff(fr), np.diff(fz))
    expected = int(np.sum(np.ceil(lengths[lengths > 0] / size)))
    assert meshes.float.nb_faces == expected * N_SECTORS
    for part in (meshes.float, meshes.bag, meshes.cylinder, meshes.lid):
        assert part.n == N_SECTORS
    hull = meshes.hull()
    assert hull.n == N_SECTORS  # still rotation symmetric after joining
    assert hull.nb_faces == sum(m.nb_faces for m in (meshes.float, meshes.bag, meshes.cylinder))


def test_basis_modes_partition_rigid_heave(geometry):
    device, _, (r, z), meshes = geometry
    hull = meshes.hull()
    modes = bmodes.basis_modes(hull, r, z)
    n = device.bag.n_elements
    assert list(modes) == basis_mode_names(n) and len(modes) == 2 * n
    c = bmodes.rigid_heave_combination(list(modes))
    rigid = sum(ci * u for ci, u in zip(c, modes.values()))
    assert np.allclose(rigid, [0.0, 0.0, 1.0], atol=1e-12)
    part = np.asarray(hull.faces_metadata["part"])
    for name, u in modes.items():
        if name.startswith("bag_"):
            assert np.all(u[part != bm.PART_BAG] == 0)
        if name.startswith("bag_r_"):
            assert np.all(u[:, 2] == 0) and np.max(np.abs(u)) > 0.5
    # a radial hat mode changes the bag volume by about 2 pi r_k h |normal| (one node moved)
    k = n // 2
    u = modes[f"bag_r_{k:02d}"]
    dvol = np.sum(np.einsum("ij,ij->i", u, hull.faces_normals) * hull.faces_areas)
    h = device.bag.element_length
    assert dvol > 0 and dvol == pytest.approx(2 * math.pi * r[k - 1] * h, rel=0.1)


def test_bad_input_names_the_field(reference_device):
    fb = reference_device.float_body
    with pytest.raises(ValueError, match="draught"):
        bm.float_mesh(draught=fb.cone_height + 0.1, tan_alpha=fb.tan_alpha,
                      cone_height=fb.cone_height, pipe_length=fb.pipe_length,
                      pipe_radius=fb.pipe_radius, r_top=0.02)
    with pytest.raises(ValueError, match="n_sectors"):
        bm.lid_mesh(0.5, n_sectors=2)
    r, z = tube_nodes(reference_device, 0.6)
    with pytest.raises(ValueError, match="nodes_z"):
        bm.device_meshes(reference_device, r, z - 0.1, 0.6)

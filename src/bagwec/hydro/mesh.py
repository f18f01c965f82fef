"""Axisymmetric Capytaine meshes of the float, the bag and the bottom cylinder.

Every wetted surface of the device is a surface of revolution about the z axis. Each is
built here from a meridian polyline (r, z) traversed from its top end to its bottom end, so
that the outward normal (from the device into the water) of the segment with direction
(dr, dz) is (-dz, dr) / |(dr, dz)|. The polyline is revolved into one wedge of
``n_sectors`` quadrilaterals (triangles on the axis) and wrapped in a
``capytaine.RotationSymmetricMesh``: the BEM then uses the block-circulant solver (25-35 times
faster than a merged mesh, measured with capytaine 3.0.0 on 2 cores). The wedge is built here
rather than with ``RotationSymmetricMesh.from_profile_points``, which sorts the points by z
and inverts half of a top-to-bottom profile with flat parts.

Geometry (z up, z = 0 at the mean waterline):

- float: the cone (apex at z = -draught, half angle alpha from the axis) from the waterline
  radius r_w = draught tan(alpha) down to where its radius equals the pipe radius, then the
  pipe side down to the bag top at z = -draught - pipe_length, then the annulus between the
  pipe radius and the bag's top radius (facing down if the pipe is wider, up otherwise);
- bag: the tendon polyline from node 1 (top, r = R_top) to node N+1 (bottom, r = R_bot), with
  ``panels_per_element`` panels per element along the meridian;
- cylinder: the top annulus from R_bot to the cylinder radius (the bag's bottom disc covers
  r < R_bot and is not wetted), the side and the bottom disc;
- lid: a disc at z = 0 of radius r_w covering the float's waterplane (against irregular
  frequencies), with the same number of sectors, normal down.

Float, bag and cylinder close with the waterplane into one solid: its volume by the
divergence theorem, V = sum(z_c n_z dA) over the wetted panels (the waterplane adds 0), is the
displaced volume. A polygonal cross-section of n sectors has the area of the circle times
sin(2 pi / n) / (2 pi / n); volumes and waterplane areas of the mesh are the exact ones times
this factor (``sector_area_factor``).

Each face carries metadata ``part`` (0 float, 1 bag, 2 cylinder, 3 lid) and ``segment`` (the
index of the meridian segment it comes from; for the bag the element index n - 1 of element n
between nodes n and n+1), used by ``bagwec.hydro.modes``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from bagwec.config import paths

PART_FLOAT, PART_BAG, PART_CYLINDER, PART_LID = 0, 1, 2, 3
DEFAULT_N_SECTORS = 48
DEFAULT_PANEL_SIZE = 0.04  # target panel length along the meridian [m]
DEFAULT_PANELS_PER_ELEMENT = 2


def import_capytaine():
    """The capytaine module: bagwec's one import of it (`bagwec.hydro.bem` too).

    capytaine makes its own cache folder when it is imported (under the home folder by
    default): `bagwec.config.paths.prepare_capytaine_cache` first points it at a writable
    folder under bagwec's cache, so a read-only home does not break the import.
    """
    if "capytaine" not in sys.modules:
        paths.prepare_capytaine_cache()
    try:
        import capytaine as cpt
    except ImportError as err:  # pragma: no cover - environment problem
        raise ImportError("bagwec.hydro needs capytaine (pip install capytaine)") from err
    return cpt


def sector_area_factor(n_sectors: int) -> float:
    """Ratio of the area of a regular n-gon inscribed in a circle to the circle's area [-].

    ``sin(2 pi / n) / (2 pi / n)``; mesh volumes and waterplane areas are the exact values of
    the surface of revolution times this factor.
    """
    angle = 2.0 * np.pi / n_sectors
    return float(np.sin(angle) / angle)


def _check_sectors(n_sectors: int) -> None:
    if int(n_sectors) != n_sectors or n_sectors < 3:
        raise ValueError(f"n_sectors = {n_sectors!r}: must be an integer >= 3")


def refine_polyline(r, z, panels_per_segment) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Subdivide each segment of a meridian polyline into equal panels.

    Parameters
    ----------
    r, z : array_like, shape (P,)
        Polyline points [m], top end first.
    panels_per_segment : int or array_like of int, shape (P-1,)
        Number of panels per segment (>= 1).

    Returns
    -------
    r_fine, z_fine : ndarray, shape (Q,)
        Refined points [m].
    segment : ndarray of int, shape (Q-1,)
        Index of the original segment of each refined panel.
    """
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    counts = np.broadcast_to(np.asarray(panels_per_segment, dtype=int), (len(r) - 1,))
    if np.any(counts < 1):
        raise ValueError(f"panels_per_segment = {counts.tolist()}: each must be >= 1")
    r_fine, z_fine, segment = [r[0]], [z[0]], []
    for i, m in enumerate(counts):
        t = np.arange(1, m + 1) / m
        r_fine.extend(r[i] + t * (r[i + 1] - r[i]))
        z_fine.extend(z[i] + t * (z[i + 1] - z[i]))
        segment.extend([i] * m)
    return np.array(r_fine), np.array(z_fine), np.array(segment, dtype=int)


def panels_for_length(lengths, panel_size: float) -> np.ndarray:
    """Number of panels ceil(length / panel_size), at least 1, for each segment length [m]."""
    if panel_size <= 0:
        raise ValueError(f"panel_size = {panel_size!r}: must be > 0 m")
    return np.maximum(1, np.ceil(np.asarray(lengths) / panel_size - 1e-9)).astype(int)


def revolve_polyline(r, z, n_sectors: int, *, part: int, segment=None, name: str | None = None):
    """Revolve a meridian polyline about the z axis into a rotation-symmetric mesh.

    The polyline is traversed from its top end to its bottom end; the normal of the panel of
    segment (dr, dz) is (-dz, dr) in the meridian plane (outward from a solid on the axis side).
    Zero-length segments are dropped; points on the axis give triangles.

    Parameters
    ----------
    r, z : array_like, shape (Q,)
        Meridian points [m] (r >= 0).
    n_sectors : int
        Number of sectors of the rotation symmetry.
    part : int
        Value of the ``part`` face metadata.
    segment : array_like of int, shape (Q-1,), optional
        Value of the ``segment`` metadata for each panel (default: its index).
    name : str, optional
        Mesh name.

    Returns
    -------
    capytaine.RotationSymmetricMesh
    """
    cpt = import_capytaine()
    _check_sectors(n_sectors)
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    if np.any(r < 0):
        raise ValueError(f"r = {r.min()!r}: meridian radii must be >= 0 m")
    segment = np.arange(len(r) - 1) if segment is None else np.asarray(segment, dtype=int)
    angle = 2.0 * np.pi / n_sectors
    c, s = np.cos(angle), np.sin(angle)
    first = np.column_stack([r, np.zeros_like(r), z])  # (Q, 3) on the plane y = 0
    second = np.column_stack([c * r, s * r, z])  # (Q, 3) rotated by one sector
    vertices = np.concatenate([first, second])
    q = len(r)
    faces, seg_meta = [], []
    mid = np.array([np.cos(angle / 2), np.sin(angle / 2), 0.0])
    for i in range(q - 1):
        dr, dz = r[i + 1] - r[i], z[i + 1] - z[i]
        if np.hypot(dr, dz) < 1e-12:
            continue
        quad = [i, i + 1, q + i + 1, q + i]
        # drop the duplicated vertex of a panel touching the axis
        if r[i] < 1e-12:
            quad = [i, i + 1, q + i + 1]
        elif r[i + 1] < 1e-12:
            quad = [i, i + 1, q + i]
        pts = vertices[quad]
        normal = np.cross(pts[1] - pts[0], pts[2] - pts[0])
        wanted = -dz * mid + np.array([0.0, 0.0, dr])
        if np.dot(normal, wanted) < 0:
            quad = quad[::-1]
        faces.append(quad)
        seg_meta.append(segment[i])
    n_faces = len(faces)
    wedge = cpt.Mesh(
        vertices=vertices,
        faces=faces,
        faces_metadata={
            "part": np.full(n_faces, part, dtype=int),
            "segment": np.array(seg_meta, dtype=int),
        },
        auto_check=False,
    )
    if wedge.nb_faces != n_faces:  # clean_mesh removed a face: metadata would still be right,
        raise ValueError(f"{name}: degenerate panels in the meridian polyline")
    return cpt.RotationSymmetricMesh(wedge=wedge, n=n_sectors, name=name)


def float_profile(*, draught: float, tan_alpha: float, cone_height: float, pipe_length: float,
                  pipe_radius: float, r_top: float) -> tuple[np.ndarray, np.ndarray]:
    """Meridian corner points of the wetted float, top (waterline) first [m].

    Cone r = (z + draught) tan(alpha) from the waterline to r = pipe_radius, pipe side down to
    z = -draught - pipe_length, annulus to r = r_top.
    """
    if not 0 < draught < cone_height:
        raise ValueError(f"draught = {draught!r} m: must be in (0, cone_height = {cone_height}) m"
                         " (the cone must pierce the waterline)")
    if tan_alpha <= 0:
        raise ValueError(f"tan_alpha = {tan_alpha!r}: must be > 0")
    if pipe_radius <= 0 or pipe_length < 0 or r_top < 0:
        raise ValueError(f"pipe_radius = {pipe_radius!r}, pipe_length = {pipe_length!r}, "
                         f"r_top = {r_top!r}: need pipe_radius > 0, pipe_length >= 0, r_top >= 0")
    r_waterline = draught * tan_alpha
    if pipe_radius >= r_waterline:
        raise ValueError(f"pipe_radius = {pipe_radius!r} m: must be below the waterline radius "
                         f"{r_waterline:.4f} m")
    z_junction = -draught + pipe_radius / tan_alpha
    z_bag_top = -draught - pipe_length
    r_pts = [r_waterline, pipe_radius, pipe_radius, r_top]
    z_pts = [0.0, z_junction, z_bag_top, z_bag_top]
    return np.array(r_pts), np.array(z_pts)


def cylinder_profile(*, z_top: float, radius: float, height: float,
                     r_bottom: float) -> tuple[np.ndarray, np.ndarray]:
    """Meridian corner points of the wetted cylinder (top annulus, side, bottom) [m]."""
    if radius <= 0 or height <= 0:
        raise ValueError(f"cylinder radius = {radius!r}, height = {height!r}: must be > 0 m")
    if not 0 <= r_bottom <= radius:
        raise ValueError(f"r_bottom = {r_bottom!r} m: must be in [0, cylinder radius {radius}] m")
    return (np.array([r_bottom, radius, radius, 0.0]),
            np.array([z_top, z_top, z_top - height, z_top - height]))


def _profile_mesh(r, z, n_sectors, panel_size, part, name):
    lengths = np.hypot(np.diff(r), np.diff(z))
    counts = panels_for_length(lengths, panel_size)
    counts[lengths < 1e-12] = 1
    r_f, z_f, seg = refine_polyline(r, z, counts)
    return revolve_polyline(r_f, z_f, n_sectors, part=part, segment=seg, name=name)


def float_mesh(*, draught: float, tan_alpha: float, cone_height: float, pipe_length: float,
               pipe_radius: float, r_top: float, n_sectors: int = DEFAULT_N_SECTORS,
               panel_size: float = DEFAULT_PANEL_SIZE):
    """Wetted float (cone below the waterline, pipe, pipe-bottom annulus) [m], see module."""
    r, z = float_profile(draught=draught, tan_alpha=tan_alpha, cone_height=cone_height,
                         pipe_length=pipe_length, pipe_radius=pipe_radius, r_top=r_top)
    return _profile_mesh(r, z, n_sectors, panel_size, PART_FLOAT, "float")


def bag_mesh(nodes_r, nodes_z, *, n_sectors: int = DEFAULT_N_SECTORS,
             panels_per_element: int = DEFAULT_PANELS_PER_ELEMENT):
    """Bag surface of revolution of the tendon polyline (node 1 at the top) [m].

    Parameters
    ----------
    nodes_r, nodes_z : array_like, shape (N+1,)
        Node radii and elevations [m], node 1 (top) first.
    n_sectors : int
        Number of sectors.
    panels_per_element : int
        Panels per tendon element along the meridian.
    """
    nodes_r = np.asarray(nodes_r, dtype=float)
    nodes_z = np.asarray(nodes_z, dtype=float)
    if nodes_r.shape != nodes_z.shape or nodes_r.ndim != 1 or len(nodes_r) < 2:
        raise ValueError(f"nodes_r, nodes_z shapes {nodes_r.shape}, {nodes_z.shape}: "
                         "must be equal 1-D with at least 2 nodes")
    if np.any(nodes_r < 0):
        raise ValueError(f"nodes_r min = {nodes_r.min()!r} m: must be >= 0")
    r_f, z_f, seg = refine_polyline(nodes_r, nodes_z, panels_per_element)
    return revolve_polyline(r_f, z_f, n_sectors, part=PART_BAG, segment=seg, name="bag")


def cylinder_mesh(*, z_top: float, radius: float, height: float, r_bottom: float,
                  n_sectors: int = DEFAULT_N_SECTORS, panel_size: float = DEFAULT_PANEL_SIZE):
    """Wetted bottom cylinder hanging below z_top (top annulus, side, bottom) [m]."""
    r, z = cylinder_profile(z_top=z_top, radius=radius, height=height, r_bottom=r_bottom)
    return _profile_mesh(r, z, n_sectors, panel_size, PART_CYLINDER, "cylinder")


def lid_mesh(radius: float, *, n_sectors: int = DEFAULT_N_SECTORS,
             panel_size: float = DEFAULT_PANEL_SIZE):
    """Disc at z = 0 of the given radius [m] (waterplane lid), normal down (into the fluid
    below, as capytaine wants it)."""
    if radius <= 0:
        raise ValueError(f"lid radius = {radius!r} m: must be > 0")
    return _profile_mesh(np.array([radius, 0.0]), np.zeros(2), n_sectors, panel_size,
                         PART_LID, "lid")


@dataclass(frozen=True)
class DeviceMeshes:
    """Wetted meshes of one device equilibrium (all with ``n_sectors`` sectors).

    Attributes
    ----------
    float, bag, cylinder, lid : capytaine.RotationSymmetricMesh
    nodes_r, nodes_z : ndarray, shape (N+1,)
        Bag nodes [m] the bag mesh was built from.
    waterline_radius : float
        Float radius at z = 0 [m].
    n_sectors : int
    """

    float: object
    bag: object
    cylinder: object
    lid: object
    nodes_r: np.ndarray
    nodes_z: np.ndarray
    waterline_radius: float
    n_sectors: int

    def hull(self):
        """Joined float + bag + cylinder mesh (still rotation symmetric)."""
        return self.float.join_meshes(self.bag, self.cylinder, name="device")


def device_meshes(device, nodes_r, nodes_z, draught: float, *,
                  n_sectors: int = DEFAULT_N_SECTORS, panel_size: float = DEFAULT_PANEL_SIZE,
                  panels_per_element: int = DEFAULT_PANELS_PER_ELEMENT) -> DeviceMeshes:
    """Meshes of a device at given bag nodes and draught.

    Parameters
    ----------
    device : bagwec.config.device.Device
        Uses ``float_body`` (tan_alpha, cone_height, pipe_length, pipe_radius) and
        ``cylinder`` (radius, height).
    nodes_r, nodes_z : array_like, shape (N+1,)
        Bag nodes [m], node 1 at the pipe bottom (z = -draught - pipe_length).
    draught : float
        Depth of the cone apex below the waterline [m].
    n_sectors, panel_size, panels_per_element
        Resolution: sectors, target meridian panel length [m] on float, cylinder and lid,
        panels per tendon element.
    """
    fb, cyl = device.float_body, device.cylinder
    nodes_r = np.asarray(nodes_r, dtype=float)
    nodes_z = np.asarray(nodes_z, dtype=float)
    z_bag_top = -draught - fb.pipe_length
    tol = 1e-6 * max(1.0, abs(z_bag_top))
    if abs(nodes_z[0] - z_bag_top) > tol:
        raise ValueError(f"nodes_z[0] = {nodes_z[0]!r} m: node 1 must be at the pipe bottom "
                         f"z = {z_bag_top!r} m")
    flt = float_mesh(draught=draught, tan_alpha=fb.tan_alpha, cone_height=fb.cone_height,
                     pipe_length=fb.pipe_length, pipe_radius=fb.pipe_radius,
                     r_top=nodes_r[0], n_sectors=n_sectors, panel_size=panel_size)
    bag = bag_mesh(nodes_r, nodes_z, n_sectors=n_sectors, panels_per_element=panels_per_element)
    cylm = cylinder_mesh(z_top=nodes_z[-1], radius=cyl.radius, height=cyl.height,
                         r_bottom=nodes_r[-1], n_sectors=n_sectors, panel_size=panel_size)
    r_w = draught * fb.tan_alpha
    lid = lid_mesh(r_w, n_sectors=n_sectors, panel_size=panel_size)
    return DeviceMeshes(float=flt, bag=bag, cylinder=cylm, lid=lid, nodes_r=nodes_r,
                        nodes_z=nodes_z, waterline_radius=r_w, n_sectors=n_sectors)


def meshes_from_equilibrium(eq, **resolution) -> DeviceMeshes:
    """Meshes of a ``bagwec.statics.chain.Equilibrium`` (uses nodes_r, nodes_z, draught, device)."""
    return device_meshes(eq.device, eq.nodes_r, eq.nodes_z, eq.draught, **resolution)


def enclosed_volume(*meshes) -> float:
    """Volume below z = 0 enclosed by wetted meshes with outward normals [m3].

    Divergence theorem with F = (0, 0, z): V = sum over panels of z_c n_z dA; a closing
    waterplane at z = 0 contributes nothing. Exact for planar panels (z_c the area centroid).
    """
    total = 0.0
    for mesh in meshes:
        total += float(np.sum(mesh.faces_centers[:, 2] * mesh.faces_normals[:, 2]
                              * mesh.faces_areas))
    return total

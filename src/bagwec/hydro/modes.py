"""BEM basis modes of the float, the bag and the bottom cylinder.

One coordinate-agnostic basis (``docs/architecture.md``, "BEM basis modes") used by the
frequency-domain model and the nonlinear model alike. The bag is the surface of revolution of
the tendon polyline of N straight elements between nodes (R_n, Z_n), n = 1..N+1 (node 1 at
the top, fixed to the float's pipe; node N+1 at the bottom, fixed to the cylinder). On the
element n between nodes n and n+1 a point at fraction s in [0, 1] of the element moves as

    u(s) = (1 - s) u_n + s u_{n+1}                                    (hat interpolation)

with u_k the displacement of node k. The 2N basis modes, in this order (the names:
``statics.chain.basis_mode_names``), are

- ``float_heave``: u = e_z on every float panel (cone, pipe, pipe-bottom annulus) AND the
  vertical hat function of node 1 on the bag (node 1 moves with the pipe);
- ``cylinder_heave``: u = e_z on every cylinder panel AND the vertical hat function of node
  N+1 on the bag;
- ``bag_r_NN`` for NN = 02..N: u = phi_NN(s) e_r on the bag, phi_NN the hat function of node
  NN (1 at node NN, 0 at nodes NN-1 and NN+1), e_r the unit radial vector;
- ``bag_z_NN`` for NN = 02..N: u = phi_NN(s) e_z on the bag.

The BEM uses the normal displacement u . n at each panel centre, n outward from the device
into the water; s is the projection of the panel centre (r_c, z_c) on the element in the
meridian plane. The hat functions sum to one, so the rigid vertical translation of the whole
device is float_heave + cylinder_heave + sum(bag_z_NN) (``rigid_heave_combination``). A model
with generalized coordinates q maps to this basis with T = d(basis amplitudes)/dq at the
mean equilibrium: A_q = T^T A T, B_q = T^T B T, X_q = T^T X.
"""

from __future__ import annotations

import numpy as np

from bagwec.hydro.mesh import PART_BAG, PART_CYLINDER, PART_FLOAT
from bagwec.statics.chain import basis_mode_names

#: Bump when the definition above changes: it enters the database content hash.
MODE_DEFINITION_VERSION = "bagwec-modes-1"

MODE_DEFINITION = (
    "2N modes on the tendon polyline of N straight elements, nodes n = 1..N+1 (1 = top). "
    "float_heave: e_z on the float and the vertical hat of node 1 on the bag; "
    "cylinder_heave: e_z on the cylinder and the vertical hat of node N+1; "
    "bag_r_NN / bag_z_NN (NN = 2..N): radial / vertical hat of node NN, linear along the two "
    "adjacent elements. Normal displacement u.n at panel centres, n out of the device. "
    "Rigid heave of the device = float_heave + cylinder_heave + sum(bag_z_NN)."
)


def rigid_heave_combination(names) -> np.ndarray:
    """Amplitudes of the basis modes for a unit rigid heave of the whole device [-].

    1 for float_heave, cylinder_heave and every bag_z_NN, 0 for bag_r_NN.
    """
    c = np.zeros(len(names))
    for i, name in enumerate(names):
        if name in ("float_heave", "cylinder_heave") or name.startswith("bag_z_"):
            c[i] = 1.0
        elif not name.startswith("bag_r_"):
            raise ValueError(f"mode name {name!r}: not a bagwec basis mode")
    return c


def bag_hat_weights(centres, segment, nodes_r, nodes_z) -> tuple[np.ndarray, np.ndarray]:
    """Hat-function weights of bag panel centres on their element's two end nodes.

    Parameters
    ----------
    centres : ndarray, shape (F, 3)
        Panel centres [m].
    segment : ndarray of int, shape (F,)
        Element index (0-based: element n - 1 joins nodes n and n+1).
    nodes_r, nodes_z : ndarray, shape (N+1,)
        Bag nodes [m].

    Returns
    -------
    s : ndarray, shape (F,)
        Fraction along the element, clipped to [0, 1]; weight of the lower node, 1 - s of the
        upper node.
    e_r : ndarray, shape (F, 3)
        Unit radial vector at each centre.
    """
    r_c = np.hypot(centres[:, 0], centres[:, 1])
    if np.any(r_c <= 0):
        raise ValueError("bag panel centre on the axis: the radial direction is undefined")
    e_r = np.column_stack([centres[:, 0] / r_c, centres[:, 1] / r_c, np.zeros_like(r_c)])
    p0 = np.column_stack([nodes_r[segment], nodes_z[segment]])
    d = np.column_stack([nodes_r[segment + 1], nodes_z[segment + 1]]) - p0
    rel = np.column_stack([r_c, centres[:, 2]]) - p0
    s = np.einsum("ij,ij->i", rel, d) / np.einsum("ij,ij->i", d, d)
    return np.clip(s, 0.0, 1.0), e_r


def basis_modes(mesh, nodes_r, nodes_z) -> dict[str, np.ndarray]:
    """Displacement fields of the 2N basis modes at the panel centres of a device mesh.

    Parameters
    ----------
    mesh : capytaine mesh
        Joined float + bag + cylinder mesh whose faces carry the ``part`` and ``segment``
        metadata of ``bagwec.hydro.mesh`` (face order of the mesh, wedge by wedge if symmetric).
    nodes_r, nodes_z : array_like, shape (N+1,)
        Bag nodes [m], node 1 at the top.

    Returns
    -------
    dict
        Mode name -> ndarray (nb_faces, 3) of displacement per unit amplitude [m/m], in the
        order of ``statics.chain.basis_mode_names(N)``; usable as capytaine generalized dofs.
    """
    nodes_r = np.asarray(nodes_r, dtype=float)
    nodes_z = np.asarray(nodes_z, dtype=float)
    n_elements = len(nodes_r) - 1
    part = np.asarray(mesh.faces_metadata["part"])
    segment = np.asarray(mesh.faces_metadata["segment"])
    centres = np.asarray(mesh.faces_centers)
    nb_faces = len(part)
    unknown = set(np.unique(part)) - {PART_FLOAT, PART_BAG, PART_CYLINDER}
    if unknown:
        raise ValueError(f"mesh face parts {sorted(unknown)}: only float, bag, cylinder allowed")
    bag = part == PART_BAG
    if np.any(segment[bag] >= n_elements) or np.any(segment[bag] < 0):
        raise ValueError(f"bag mesh segments up to {segment[bag].max()}: the nodes have only "
                         f"{n_elements} elements")
    s, e_r = bag_hat_weights(centres[bag], segment[bag], nodes_r, nodes_z)
    upper = segment[bag]  # 0-based index of the upper node of the element
    # (n_bag_faces, N+1) hat-function values of every node at every bag panel
    hats = np.zeros((bag.sum(), n_elements + 1))
    rows = np.arange(bag.sum())
    hats[rows, upper] = 1.0 - s
    hats[rows, upper + 1] = s

    e_z = np.array([0.0, 0.0, 1.0])
    modes = {}
    u = np.zeros((nb_faces, 3))
    u[part == PART_FLOAT] = e_z
    u[bag] = hats[:, [0]] * e_z
    modes["float_heave"] = u
    u = np.zeros((nb_faces, 3))
    u[part == PART_CYLINDER] = e_z
    u[bag] = hats[:, [n_elements]] * e_z
    modes["cylinder_heave"] = u
    for k in range(2, n_elements + 1):
        u = np.zeros((nb_faces, 3))
        u[bag] = hats[:, [k - 1]] * e_r
        modes[f"bag_r_{k:02d}"] = u
    for k in range(2, n_elements + 1):
        u = np.zeros((nb_faces, 3))
        u[bag] = hats[:, [k - 1]] * e_z
        modes[f"bag_z_{k:02d}"] = u
    assert list(modes) == basis_mode_names(n_elements)
    return modes

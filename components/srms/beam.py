"""Two-node 3-D Euler-Bernoulli beam element: stiffness, consistent mass, rotation.

Local degrees of freedom, 12 per element (node 1 then node 2)::

    u, v, w        translations along the local x (axis), y, z         [m]
    tx, ty, tz     small rotations about the local x, y, z             [rad]

Local axes follow OpenSees' ``Linear`` transformation so an OpenSees model can use the
same orientation vector: x from node 1 to node 2, y = vecxz x x (normalised), z = x x y.

The mass is the consistent one (Przemieniecki's cubic/linear interpolation, the same
matrix as OpenSees' ``elasticBeamColumn -cMass``): translations and bending from the
Hermite cubics, axial motion and twist from linear shapes, the twist inertia being the
mass per length times the section's polar radius of gyration squared (J/A for a circular
tube, whose torsion constant equals its polar moment). The rotary inertia of the section
in bending and shear deformation are left out (Euler-Bernoulli): the booms' element
slenderness L/D is 1.5 or more and their modes of interest have wavelengths of metres.
Consistent rather than lumped mass because it reproduces a rigid element's mass, centre
of mass and inertia exactly at any mesh and gives every rotational DOF some inertia, so
the assembled mass matrix is positive definite (scipy.linalg.eigh needs that).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Section:
    """Cross-section and material of a beam (thin or thick circular tube).

    Attributes
    ----------
    area_m2 : float
        Area A of the load-carrying wall [m^2].
    inertia_m4 : float
        Second moment of area about either transverse axis, Iy = Iz [m^4].
    torsion_m4 : float
        Torsion constant J (= polar moment 2 I for a circular tube) [m^4].
    youngs_modulus_Pa, shear_modulus_Pa : float
        E and G [Pa].
    """

    area_m2: float
    inertia_m4: float
    torsion_m4: float
    youngs_modulus_Pa: float
    shear_modulus_Pa: float

    @classmethod
    def tube(cls, outer_diameter_m: float, wall_m: float, youngs_modulus_Pa: float,
             shear_modulus_Pa: float) -> "Section":
        """Circular tube of outer diameter D and wall t (exact annulus, not thin-wall)."""
        ro, ri = 0.5 * outer_diameter_m, 0.5 * outer_diameter_m - wall_m
        area = np.pi * (ro ** 2 - ri ** 2)
        inertia = np.pi * (ro ** 4 - ri ** 4) / 4.0
        return cls(float(area), float(inertia), float(2.0 * inertia), youngs_modulus_Pa,
                   shear_modulus_Pa)

    @property
    def polar_gyration_m2(self) -> float:
        """J / A [m^2]: times the mass per length it is the twist inertia per length."""
        return self.torsion_m4 / self.area_m2


def local_stiffness(section: Section, length_m: float) -> np.ndarray:
    """Local stiffness matrix, shape (12, 12), N/m, N, N m/rad in the local DOF order."""
    L, E, G = length_m, section.youngs_modulus_Pa, section.shear_modulus_Pa
    k = np.zeros((12, 12))
    ea, gj = E * section.area_m2 / L, G * section.torsion_m4 / L
    k[0, 0] = k[6, 6] = ea
    k[0, 6] = -ea
    k[3, 3] = k[9, 9] = gj
    k[3, 9] = -gj
    ei = E * section.inertia_m4
    a, b, c, d = 12 * ei / L ** 3, 6 * ei / L ** 2, 4 * ei / L, 2 * ei / L
    # bending in the local x-y plane: v and tz (tz = dv/dx)
    k[1, 1] = k[7, 7] = a
    k[1, 7] = -a
    k[1, 5] = k[1, 11] = b
    k[5, 7] = k[7, 11] = -b
    k[5, 5] = k[11, 11] = c
    k[5, 11] = d
    # bending in the local x-z plane: w and ty (ty = -dw/dx, hence the opposite signs)
    k[2, 2] = k[8, 8] = a
    k[2, 8] = -a
    k[2, 4] = k[2, 10] = -b
    k[4, 8] = k[8, 10] = b
    k[4, 4] = k[10, 10] = c
    k[4, 10] = d
    return k + np.triu(k, 1).T


def local_consistent_mass(mass_per_length_kg_m: float, polar_gyration_m2: float,
                          length_m: float) -> np.ndarray:
    """Local consistent mass matrix, shape (12, 12), kg, kg m, kg m^2.

    Parameters
    ----------
    mass_per_length_kg_m : float
        Distributed mass mu [kg/m] (structure and non-structural mass alike).
    polar_gyration_m2 : float
        Polar radius of gyration squared of that mass about the beam axis [m^2]
        (J / A of the section).
    length_m : float
        Element length L [m].
    """
    L = length_m
    m = mass_per_length_kg_m * L / 420.0
    ml = np.zeros((12, 12))
    ml[0, 0] = ml[6, 6] = 140.0 * m
    ml[0, 6] = 70.0 * m
    ml[3, 3] = ml[9, 9] = 140.0 * m * polar_gyration_m2
    ml[3, 9] = 70.0 * m * polar_gyration_m2
    for (t1, r1, t2, r2, s) in ((1, 5, 7, 11, 1.0), (2, 4, 8, 10, -1.0)):
        # Hermite cubics; s flips the rotation sign in the x-z plane (ty = -dw/dx)
        ml[t1, t1] = ml[t2, t2] = 156.0 * m
        ml[t1, t2] = 54.0 * m
        ml[r1, r1] = ml[r2, r2] = 4.0 * L * L * m
        ml[r1, r2] = -3.0 * L * L * m
        ml[t1, r1] = s * 22.0 * L * m
        ml[t2, r2] = -s * 22.0 * L * m
        ml[t1, r2] = -s * 13.0 * L * m
        ml[r1, t2] = s * 13.0 * L * m
    return ml + np.triu(ml, 1).T


def local_axes(p1, p2, vecxz) -> np.ndarray:
    """Rows are the local x, y, z unit vectors in global coordinates, shape (3, 3).

    Raises
    ------
    ValueError
        Coincident nodes, or ``vecxz`` parallel to the element axis.
    """
    d = np.asarray(p2, float) - np.asarray(p1, float)
    length = np.linalg.norm(d)
    if length <= 0.0:
        raise ValueError("beam element of zero length")
    ex = d / length
    ey = np.cross(np.asarray(vecxz, float), ex)
    n = np.linalg.norm(ey)
    if n < 1e-9:
        raise ValueError("vecxz is parallel to the beam axis")
    ey /= n
    return np.vstack([ex, ey, np.cross(ex, ey)])


def to_global(matrix_local: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """T^T k T with T = blockdiag(axes x 4): a local (12, 12) matrix in global DOFs."""
    t = np.kron(np.eye(4), axes)
    return t.T @ matrix_local @ t


def element_matrices(p1, p2, vecxz, section: Section, mass_per_length_kg_m: float):
    """Global stiffness and consistent mass of one element, each shape (12, 12).

    Global DOF order per node: ux, uy, uz [m], rx, ry, rz [rad] in the global frame.
    """
    axes = local_axes(p1, p2, vecxz)
    length = float(np.linalg.norm(np.asarray(p2, float) - np.asarray(p1, float)))
    k = to_global(local_stiffness(section, length), axes)
    m = to_global(local_consistent_mass(mass_per_length_kg_m, section.polar_gyration_m2,
                                        length), axes)
    return k, m

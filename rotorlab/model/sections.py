"""Cross-section properties of shaft sections (SI units).

Axes: the section's principal axes (eta, zeta). ``I_eta`` = integral of zeta**2 dA
(governs bending in the x-zeta plane), ``I_zeta`` = integral of eta**2 dA (bending in
the x-eta plane). Shear coefficients follow Cowper (1966) and depend on Poisson's ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Section:
    """Properties of one shaft cross-section in its principal axes.

    Attributes
    ----------
    area
        Cross-section area A [m^2].
    I_eta, I_zeta
        Second area moments about the principal axes eta and zeta [m^4].
    J_p
        Polar area moment used for the polar rotary inertia rho*J_p [m^4]
        (``I_eta + I_zeta`` for every named shape).
    shear_coefficient
        Timoshenko shear coefficient kappa [-] (used only by the Timoshenko theory).
    shape
        Name of the shape (``"explicit"`` for user-given properties).
    """

    area: float
    I_eta: float
    I_zeta: float
    J_p: float
    shear_coefficient: float
    shape: str = "explicit"

    @property
    def is_circular(self) -> bool:
        """True when both principal second moments are equal (to 1e-12 relative)."""
        return abs(self.I_eta - self.I_zeta) <= 1e-12 * max(self.I_eta, self.I_zeta)


def cowper_circle(nu: float) -> float:
    """Cowper's shear coefficient of a solid circle, ``6(1+nu)/(7+6nu)``."""
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def cowper_hollow_circle(nu: float, ratio: float) -> float:
    """Cowper's shear coefficient of a hollow circle with inner/outer radius ``ratio``."""
    m2 = ratio**2
    return (
        6.0
        * (1.0 + nu)
        * (1.0 + m2) ** 2
        / ((7.0 + 6.0 * nu) * (1.0 + m2) ** 2 + (20.0 + 12.0 * nu) * m2)
    )


def cowper_rectangle(nu: float) -> float:
    """Cowper's shear coefficient of a rectangle, ``10(1+nu)/(12+11nu)``."""
    return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


def circle(*, diameter: float, nu: float, shear_coefficient: float | None = None) -> Section:
    """Solid circle of ``diameter`` [m]."""
    r = diameter / 2.0
    i = math.pi * r**4 / 4.0
    kappa = cowper_circle(nu) if shear_coefficient is None else shear_coefficient
    return Section(math.pi * r**2, i, i, 2.0 * i, kappa, "circle")


def hollow_circle(
    *,
    outer_diameter: float,
    inner_diameter: float,
    nu: float,
    shear_coefficient: float | None = None,
) -> Section:
    """Hollow circle (tube) with outer and inner diameter [m]."""
    ro, ri = outer_diameter / 2.0, inner_diameter / 2.0
    i = math.pi * (ro**4 - ri**4) / 4.0
    kappa = cowper_hollow_circle(nu, ri / ro) if shear_coefficient is None else shear_coefficient
    return Section(math.pi * (ro**2 - ri**2), i, i, 2.0 * i, kappa, "hollow_circle")


def rectangle(
    *, width: float, height: float, nu: float, shear_coefficient: float | None = None
) -> Section:
    """Rectangle of ``width`` along eta and ``height`` along zeta [m].

    ``I_eta = width * height**3 / 12`` (about eta), ``I_zeta = height * width**3 / 12``.
    """
    i_eta = width * height**3 / 12.0
    i_zeta = height * width**3 / 12.0
    kappa = cowper_rectangle(nu) if shear_coefficient is None else shear_coefficient
    return Section(width * height, i_eta, i_zeta, i_eta + i_zeta, kappa, "rectangle")


def circle_two_flats(
    *, diameter: float, flat_distance: float, nu: float, shear_coefficient: float | None = None
) -> Section:
    """Round shaft of ``diameter`` with two parallel flats ``flat_distance`` apart [m].

    The flats are normal to zeta (the section spans ``|zeta| <= flat_distance/2``), so
    ``I_eta < I_zeta``. Closed-form integrals of the circular segment; the shear
    coefficient defaults to Cowper's solid-circle value (an assumption: no closed
    form exists for this shape).
    """
    r = diameter / 2.0
    c = flat_distance / 2.0
    s = math.sqrt(r * r - c * c)
    a = math.asin(c / r)
    # A = int_{-c}^{c} 2 sqrt(r^2 - z^2) dz
    area = 2.0 * (c * s + r * r * a)
    # I_eta = int z^2 * 2 sqrt(r^2 - z^2) dz
    i_eta = 2.0 * 2.0 * (c * (2.0 * c * c - r * r) * s / 8.0 + r**4 * a / 8.0)
    # I_zeta = int (2/3) (r^2 - z^2)^(3/2) dz
    i_zeta = (2.0 / 3.0) * 2.0 * (c * (5.0 * r * r - 2.0 * c * c) * s / 8.0 + 3.0 * r**4 * a / 8.0)
    kappa = cowper_circle(nu) if shear_coefficient is None else shear_coefficient
    return Section(area, i_eta, i_zeta, i_eta + i_zeta, kappa, "circle_two_flats")

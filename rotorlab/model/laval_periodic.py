"""Periodic-coefficient Laval rotor: non-circular shaft on anisotropic bearings.

Thesis §3.1.4 and Appendix D. A point mass ``m`` sits at the middle of a massless
non-circular shaft (principal stiffnesses ``k_eta_s``, ``k_zeta_s`` along the rotating
axes eta, zeta) carried by two identical anisotropic bearings (``k_yb``, ``k_zb`` each,
so ``2 k_yb``, ``2 k_zb`` in series with the shaft, eq. 3.10/3.16). In every frame the
series stiffness is periodic with period pi/Omega::

    fixed:    K_bs(t) = ((2 K_b)^-1 + K_s(phi)^-1)^-1,   K_s(phi) = R(phi) diag(k_eta_s, k_zeta_s) R(phi)^T
    rotating: k_bs(t) = ((2 R^T K_b R)^-1 + k_s^-1)^-1,  phi = rotation_sign * Omega * t

``stiffness="exact"`` expands this matrix in its Fourier series
``sum_k K_k exp(j k 2 Omega t)`` numerically (FFT over one period, aliasing-checked,
truncated where the dropped terms sum to below ``1e-12`` of the mean part).
``stiffness="linearized"`` is the thesis' linearization in the deviatoric stiffness
(Appendix D): in the fixed frame eq. (d9)/(3.24) ``K_bs = diag(k0ybs, k0zbs) + Delta k_s I~(phi)``,
in the rotating frame eq. (d18)/(3.30) ``k_bs = diag(k0etabs, k0zetabs) + 2 Delta k_b i~(phi)``.

Rotor attributes read (any object will do; :class:`rotorlab.model.laval.LavalRotor`
provides them): see :func:`laval_parameters`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from rotorlab.model.system import PeriodicForce, PeriodicMatrix, PeriodicSystem, ProbeMap

Stiffness = Literal["exact", "linearized"]

_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # multiplication by j on (a, b) = a + j b


@dataclass(frozen=True)
class LavalParameters:
    """SI parameters of the 2-DOF Laval rotor used by :func:`laval_periodic_system`.

    Attributes
    ----------
    mass_kg
        Disk mass [kg].
    k_eta_s, k_zeta_s
        Shaft stiffness at the disk along the rotating principal axes eta, zeta [N/m].
    k_yb, k_zb
        Stiffness of *each* of the two bearings in y and z [N/m] (``inf`` = rigid).
    damping
        External (fixed-frame) viscous damping at the disk [N s/m].
    unbalance_kg_m, unbalance_phase_deg
        Unbalance ``m * eps`` [kg m] and its angle from eta [deg].
    gravity_m_s2
        Gravity vector (g_y, g_z) [m/s^2].
    rotation_sign
        +1 rotation positive about +x, -1 otherwise.
    name
        Model name.
    """

    mass_kg: float
    k_eta_s: float
    k_zeta_s: float
    k_yb: float
    k_zb: float
    damping: float = 0.0
    unbalance_kg_m: float = 0.0
    unbalance_phase_deg: float = 0.0
    gravity_m_s2: tuple[float, float] = (0.0, 0.0)
    rotation_sign: int = 1
    name: str = "laval"


_ALIASES: dict[str, tuple[str, ...]] = {
    "mass_kg": ("mass_kg", "mass", "m"),
    "k_eta_s": ("k_eta_s", "k_eta_s_N_per_m", "k_eta"),
    "k_zeta_s": ("k_zeta_s", "k_zeta_s_N_per_m", "k_zeta"),
    "k_yb": ("k_yb", "k_y_bearing", "k_yb_N_per_m", "k_y_b"),
    "k_zb": ("k_zb", "k_z_bearing", "k_zb_N_per_m", "k_z_b"),
    "damping": ("damping", "d_ext", "d_external", "damping_external", "d"),
    "unbalance_kg_m": ("unbalance_kg_m", "unbalance", "m_eps", "unbalance_me"),
    "unbalance_phase_deg": ("unbalance_phase_deg", "phase_deg", "unbalance_phase"),
    "rotation_sign": ("rotation_sign",),
    "name": ("name",),
}


def _get(obj: Any, names: tuple[str, ...]) -> Any:
    for n in names:
        if isinstance(obj, dict) and n in obj:
            return obj[n]
        if hasattr(obj, n):
            return getattr(obj, n)
    return None


def laval_parameters(rotor: Any) -> LavalParameters:
    """Read the Laval parameters from a rotor object (or mapping).

    Parameters
    ----------
    rotor
        A :class:`LavalParameters`, or any object / dict with attributes
        ``mass_kg``, ``k_eta_s``, ``k_zeta_s`` (shaft, N/m), ``k_yb``, ``k_zb``
        (each bearing, N/m; ``None``/``inf`` = rigid), optionally ``damping``
        (external, N s/m), ``unbalance_kg_m``, ``unbalance_phase_deg``,
        ``gravity_m_s2`` (vector (g_y, g_z)) or ``gravity`` (magnitude with
        ``gravity_direction_deg``), ``rotation_sign``, ``name``.

    Returns
    -------
    LavalParameters
    """
    if isinstance(rotor, LavalParameters):
        return rotor
    vals: dict[str, Any] = {}
    for key, names in _ALIASES.items():
        v = _get(rotor, names)
        if v is not None:
            vals[key] = v
    for key in ("mass_kg", "k_eta_s", "k_zeta_s"):
        if key not in vals:
            raise ValueError(f"Laval rotor lacks attribute {key!r} (one of {_ALIASES[key]})")
    for key in ("k_yb", "k_zb"):
        if key not in vals or vals[key] is None:
            vals[key] = math.inf
    g = _get(rotor, ("gravity_m_s2", "gravity_vector"))
    if g is None:
        mag = _get(rotor, ("gravity", "gravity_m_s2_magnitude", "g"))
        if mag is not None and np.ndim(mag) == 0:
            th = math.radians(float(_get(rotor, ("gravity_direction_deg",)) or 90.0))
            g = (float(mag) * math.cos(th), float(mag) * math.sin(th))
        elif mag is not None:
            g = tuple(mag)
    if g is not None:
        vals["gravity_m_s2"] = (float(g[0]), float(g[1]))
    vals["rotation_sign"] = int(vals.get("rotation_sign", 1))
    vals["name"] = str(vals.get("name", "laval"))
    for key in (
        "mass_kg",
        "k_eta_s",
        "k_zeta_s",
        "k_yb",
        "k_zb",
        "damping",
        "unbalance_kg_m",
        "unbalance_phase_deg",
    ):
        if key in vals:
            vals[key] = float(vals[key])
    return LavalParameters(**vals)


def _rot(phi: np.ndarray) -> np.ndarray:
    """Stack of rotation matrices R(phi), shape (n, 2, 2)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def _compliance(k: float) -> float:
    return 0.0 if math.isinf(k) else 1.0 / k


def stiffness_at_angle(p: LavalParameters, phi: np.ndarray, *, frame: str) -> np.ndarray:
    """Exact series shaft-bearing stiffness at shaft angles ``phi`` [rad], shape (n, 2, 2).

    ``phi`` is the angle of the eta axis from y. Fixed frame: eq. (3.16)-(3.17);
    rotating frame: eq. (3.19)-(3.21) (the matrices are evaluated and inverted
    numerically, which is the same closed form).
    """
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    R = _rot(phi)
    Cb = np.diag([_compliance(2.0 * p.k_yb), _compliance(2.0 * p.k_zb)])
    Cs = np.diag([1.0 / p.k_eta_s, 1.0 / p.k_zeta_s])
    if frame == "fixed":
        total = Cb[None] + R @ Cs[None] @ np.swapaxes(R, -1, -2)
    else:
        total = np.swapaxes(R, -1, -2) @ Cb[None] @ R + Cs[None]
    return np.linalg.inv(total)


def fourier_stiffness(
    p: LavalParameters, *, frame: str, n_terms: int | None = None, rel_tol: float = 1e-12
) -> dict[int, np.ndarray]:
    """Fourier coefficients ``{k: K_k}`` of the exact series stiffness in ``exp(j k 2 phi)``.

    The FFT grid is doubled until the retained coefficients agree to ``rel_tol``
    between grids (no aliasing); without ``n_terms`` the series is cut at the last
    coefficient whose norm exceeds ``rel_tol`` times the mean part.
    """
    n = 64
    prev = None
    while True:
        phi = np.pi * np.arange(n) / n  # one period of 2*phi
        A = stiffness_at_angle(p, phi, frame=frame)
        c = np.fft.fft(A, axis=0) / n  # c[k] ~ coefficient of exp(-j k 2 phi)? see below
        # numpy: c[k] = mean(A_i exp(-j 2 pi k i / n)) = mean(A(phi_i) exp(-j k 2 phi_i)) -> coefficient of exp(+j k 2 phi)
        scale = float(np.linalg.norm(c[0]))
        kmax = n // 2 - 1
        if prev is not None:
            m = min(kmax, prev.shape[0] // 2 - 1)
            diff = max(np.linalg.norm(c[k] - prev[k]) for k in range(-m, m + 1))
            tail = max(np.linalg.norm(c[k]) for k in (kmax - 2, kmax - 1, kmax))
            if diff <= rel_tol * scale and tail <= rel_tol * scale:
                break
        if n >= 1 << 16:
            break
        prev = c
        n *= 2
    if n_terms is None:
        # drop the longest tail whose summed norm (both signs) stays below rel_tol
        norms = np.array([np.linalg.norm(c[k]) + np.linalg.norm(c[-k]) for k in range(kmax + 1)])
        tail = np.cumsum(norms[::-1])[::-1]  # tail[k] = sum of norms from k up
        keep = np.nonzero(tail > rel_tol * scale)[0]
        n_terms = int(keep[-1]) if keep.size else 0
    out = {0: c[0].real.copy()}
    for k in range(1, n_terms + 1):
        out[k] = c[k]
        out[-k] = np.conj(c[k])  # real matrix: exact conjugate pairs
    return out


def linearized_stiffness(p: LavalParameters, *, frame: str) -> dict[int, np.ndarray]:
    """Thesis' linearized series stiffness (Appendix D) as ``{k: K_k}`` in ``exp(j k 2 phi)``.

    Fixed frame, eq. (d9)/(3.24): ``diag(k0ybs, k0zbs) + Delta k_s [[cos 2phi, sin 2phi], [sin 2phi, -cos 2phi]]``
    with ``k0ybs = 2 k_yb k0s / (2 k_yb + k0s)``. Rotating frame, eq. (d18)/(3.30):
    ``diag(k0etabs, k0zetabs) + 2 Delta k_b [[cos 2phi, -sin 2phi], [-sin 2phi, -cos 2phi]]``
    with ``k0etabs = 2 k0b k_eta_s / (2 k0b + k_eta_s)``, ``k0b = (k_yb + k_zb) / 2``.
    (The signs of the sin terms are the thesis' with its ``alpha = -phi``.)
    """
    k0s = 0.5 * (p.k_eta_s + p.k_zeta_s)
    dks = 0.5 * (p.k_eta_s - p.k_zeta_s)

    def ser(kb2: float, ks: float) -> float:
        return ks if math.isinf(kb2) else kb2 * ks / (kb2 + ks)

    if frame == "fixed":
        k0 = np.diag([ser(2.0 * p.k_yb, k0s), ser(2.0 * p.k_zb, k0s)])
        # d * [[cos, sin], [sin, -cos]] = d/2 [[1, -j], [-j, -1]] e^{j2phi} + conj
        a = 0.5 * dks * np.array([[1.0, -1j], [-1j, -1.0]])
    else:
        if math.isinf(p.k_yb) or math.isinf(p.k_zb):
            raise ValueError(
                "the rotating-frame linearization (d18) needs finite bearing stiffnesses"
            )
        k0b = 0.5 * (p.k_yb + p.k_zb)
        dkb = 0.5 * (p.k_yb - p.k_zb)
        k0 = np.diag([ser(2.0 * k0b, p.k_eta_s), ser(2.0 * k0b, p.k_zeta_s)])
        # 2 dkb [[cos, -sin], [-sin, -cos]] = dkb [[1, j], [j, -1]] e^{j2phi} + conj
        a = dkb * np.array([[1.0, 1j], [1j, -1.0]])
    return {0: k0, 1: a, -1: np.conj(a)}


def laval_periodic_system(
    rotor: Any,
    *,
    frame: Literal["fixed", "rotating"] = "fixed",
    stiffness: Stiffness = "exact",
    n_terms: int | None = None,
) -> PeriodicSystem:
    """Equations of motion of the Laval rotor with non-circular shaft on anisotropic bearings.

    Parameters
    ----------
    rotor
        Laval rotor (see :func:`laval_parameters` for the attributes read).
    frame
        ``"fixed"`` (y, z of the disk) or ``"rotating"`` (eta, zeta).
    stiffness
        ``"exact"`` (default; Fourier series of eq. 3.17 / 3.21) or ``"linearized"``
        (thesis Appendix D, eq. 3.24 / 3.30).
    n_terms
        Highest harmonic of 2*Omega kept in the exact series; default: as many as
        needed for a truncation below 1e-12 of the mean stiffness.

    Returns
    -------
    PeriodicSystem
        With loads ``"unbalance"`` and ``"gravity"`` (when non-zero) and the rotor's
        probes (``rotor.probe_maps()`` if it has them, else ``disk_y`` at 0 deg and
        ``disk_z`` at 90 deg).

    Notes
    -----
    Rotating frame (``y + j z = exp(j s Omega t)(eta + j zeta)``): mass ``m I``,
    Coriolis ``2 s m Omega J``, centrifugal ``-m Omega^2 I``; the external damping
    ``d`` adds ``d I`` and ``s d Omega J`` (eq. 3.37, 4.16) with ``J = [[0, -1], [1, 0]]``.
    Loads: unbalance ``m eps Omega^2 e^{j(s Omega t + delta)}`` (fixed) / constant
    (rotating); gravity constant (fixed) / ``e^{-j s Omega t}`` (rotating).
    """
    if frame not in ("fixed", "rotating"):
        raise ValueError(f"frame must be 'fixed' or 'rotating', got {frame!r}")
    if stiffness not in ("exact", "linearized"):
        raise ValueError(f"stiffness must be 'exact' or 'linearized', got {stiffness!r}")
    p = laval_parameters(rotor)
    s = 1 if p.rotation_sign >= 0 else -1
    m = p.mass_kg
    eye = np.eye(2)
    if stiffness == "exact":
        kphi = fourier_stiffness(p, frame=frame, n_terms=n_terms)
    else:
        kphi = linearized_stiffness(p, frame=frame)
    # harmonic k in phi = s*Omega*t  ->  harmonic s*k in t
    k_terms: dict[tuple[int, int], np.ndarray] = {(0, s * k): a for k, a in kphi.items()}
    c_terms: dict[tuple[int, int], np.ndarray] = {}
    if p.damping:
        c_terms[(0, 0)] = p.damping * eye
    if frame == "rotating":
        c_terms[(1, 0)] = 2.0 * s * m * _J
        k_terms[(2, 0)] = -m * eye
        if p.damping:
            k_terms[(1, 0)] = s * p.damping * _J
    M = PeriodicMatrix.constant(m * eye)
    C = PeriodicMatrix(2, c_terms)
    K = PeriodicMatrix(2, k_terms)

    delta = math.radians(p.unbalance_phase_deg)
    ue = p.unbalance_kg_m
    gy, gz = p.gravity_m_s2
    loads: dict[str, PeriodicForce] = {}
    if frame == "fixed":
        # m eps Omega^2 (cos(s Omega t + delta), sin(s Omega t + delta)) = Re/Im of e^{j(s Omega t + delta)}
        w = ue * np.exp(1j * delta)
        fu = 0.5 * np.array([w, -1j * w])  # coefficient of e^{j Omega t} for s = +1
        unb = {(2, s): fu, (2, -s): np.conj(fu)}
        grav = {(0, 0): m * np.array([gy, gz])}
    else:
        unb = {(2, 0): ue * np.array([math.cos(delta), math.sin(delta)])}
        # (eta + j zeta) part of gravity = e^{-j s Omega t} (g_y + j g_z) m
        gw = m * (gy + 1j * gz)
        fg = 0.5 * np.array([gw, -1j * gw])  # coefficient of e^{-j s Omega t}
        grav = {(0, -s): fg, (0, s): np.conj(fg)}
    if ue:
        loads["unbalance"] = PeriodicForce(2, unb)
    if gy or gz:
        loads["gravity"] = PeriodicForce(2, grav)
    probes: tuple[ProbeMap, ...] = ()
    if hasattr(rotor, "probe_maps"):
        probes = tuple(rotor.probe_maps())
    if not probes:
        probes = (
            ProbeMap("disk_y", 0.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),
            ProbeMap("disk_z", 90.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),
        )
    labels = ("disk:v", "disk:w")
    return PeriodicSystem(
        frame=frame,
        M=M,
        C=C,
        K=K,
        loads=loads,
        probes=probes,
        dof_labels=labels,
        node_x=np.zeros(0),
        lateral_dofs=np.array([[0, 1]]),
        rotation_sign=s,
        name=p.name,
    )

"""Low-speed accuracy of the reduced Campbell sweep against converged full-order Hill values.

Below ~300 rpm the higher modes of F.1 lie far above the harmonic window
``|lambda| <= 4 Omega (U + 1)`` that decides the truncation U of the dense full path (and
of the reduced selection): their eigenvectors spread over many harmonic blocks (the
frozen rotor's frequency changes with its angle) and need a much larger U. The reduced
Campbell sweep gives each eigenvalue its own truncation
(:mod:`rotorlab.solve.reduced_truncation`). The reference here is independent of that
code: every eigenvalue of the dense full-order Hill matrix at a large U (LAPACK on the
whole matrix; benchmarks/bench_campbell_accuracy.py shows that these values agree with
Floquet exponents, which have no truncation, to < 1e-12 at 75 and 150 rpm).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.units import RPM_TO_RAD_S as RPM

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


@pytest.fixture(scope="module")
def f1():
    return load_model(MODELS / "laval_aniso.toml").assemble()


def _dense_all(system, omega, U):
    """Every eigenvalue of the dense full-order Hill matrix at truncation U."""
    from rotorlab.solve.hill_eigenproblem import hill_eig, hill_eigenproblem

    A, B = hill_eigenproblem(system, omega, U)
    return hill_eig(A, B, U, vectors=False)[0]


def _sweep(system, w, **opts):
    from rotorlab.solve.reduced_sweep import ReducedSweep

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ReducedSweep(system, **opts).grid(w, refine_all=True)


def _classes(lam, omega, rel=1e-6):
    """Number of distinct exponents among ``lam`` modulo ``j 2 Omega`` (and conjugation)."""
    out: list[complex] = []
    for x in lam:
        for y in out:
            for z in (y, np.conj(y)):
                d = x - z
                d -= 2j * omega * np.round(d.imag / (2.0 * omega))
                if abs(d) <= rel * abs(x):
                    break
            else:
                continue
            break
        else:
            out.append(x)
    return len(out)


# Tolerance 2e-5 relative: the per-eigenvalue truncation tolerance is 1e-5 (change from
# U_m to U_m + 1 at check speeds, a tenth of the wanted 1e-4; in between the outermost-block
# energy share stays below a limit set from the measured change / share ratio); the
# refinement itself is converged to 1e-10 and the dense reference to ~1e-12. A wrong copy
# or mode is off by >= 1e-3 (the eigenvalues of the dense matrix near 1000 rad/s are
# ~4 rad/s apart), the window-only truncation of the full path by 8e-5 here.
TOL = 2e-5


def test_every_reported_value_is_a_converged_full_order_eigenvalue_at_150_rpm(f1):
    # 150.75 rpm (the benchmark grid's 21st speed): the dense full path uses U = 3 there
    # and its 285 and 418 rad/s values are 8e-5 off; the reduced sweep must give all six
    # exponents below the cutoff (68, 92, 285, 418, 1036, 1100 rad/s, modulo j 2 Omega), each
    # within TOL of an eigenvalue of the dense Hill matrix at U = 10 (converged there to
    # 5e-10, see the module docstring)
    w = np.linspace(140.0, 150.754, 10) * RPM
    e = _sweep(f1, w)[-1]
    ref = _dense_all(f1, float(w[-1]), 10)
    lam = np.asarray(e.eigenvalues)
    assert _classes(lam, e.omega) == 6
    d = [np.min(np.abs(ref - x)) / abs(x) for x in lam]
    assert max(d) <= TOL, d
    assert max(int(u) for u in e.info["mode_harmonics"]) > int(e.info["selection_harmonics"])
    # the window-only truncation (the full path's rule) is off by more: the check can fail
    old = _sweep(f1, w, mode_truncation=False)[-1]
    d_old = [np.min(np.abs(ref - x)) / abs(x) for x in np.asarray(old.eigenvalues)]
    assert max(d_old) > 2 * TOL


@pytest.mark.slow
@pytest.mark.parametrize(("rpm", "u_ref"), [(75.377, 14), (22.613, 18)])
def test_low_speed_values_converged_or_not_reported(f1, rpm, u_ref):
    # 75 rpm: every value needs U_m up to 10 (dense full path: U = 5, 1.3e-5 off); 22.6
    # rpm: the higher modes are not converged by u_max = 10 and must not be reported
    # (listed in info["unconverged_eigenvalues"]), the others must be within TOL of the
    # dense Hill matrix at a large U
    w = np.linspace(rpm - 7.5, rpm, 10) * RPM
    e = _sweep(f1, w)[-1]
    ref = _dense_all(f1, float(w[-1]), u_ref)
    lam = np.asarray(e.eigenvalues)
    assert lam.size >= 1
    d = [np.min(np.abs(ref - x)) / abs(x) for x in lam]
    assert max(d) <= TOL, d
    if rpm < 50:
        assert len(e.info["unconverged_eigenvalues"]) > 0
    else:
        assert _classes(lam, e.omega) == 6


def test_continuation_at_low_speed_gives_the_reduced_solve_exponents(f1):
    # 100-250 rpm (20 speeds): the continuation carries one value per exponent (copies and
    # the eigenvector MAC decide, see docs/reduced-sweep.md); at every speed its set must
    # hold the same exponents as a reduced solve there, modulo j 2 Omega and conjugation,
    # to TOL (the same eigenpairs, each within the truncation tolerance; measured 2.6e-7
    # on the whole F.1 grid; another exponent is >= 1e-4 away), and the continuation must
    # actually be used
    from rotorlab.solve.reduced_truncation import class_distance

    w = np.linspace(100.0, 250.0, 20) * RPM
    cont = _sweep(f1, w)
    ref = _sweep(f1, w, continuation=False)
    assert sum(bool(e.info.get("continued")) for e in cont) >= 5
    for a, b in zip(cont, ref, strict=True):
        x, y = np.asarray(a.eigenvalues), np.asarray(b.eigenvalues)
        assert x.size == y.size == 6, a.omega / RPM
        d = class_distance(x[:, None], y[None, :], a.omega)
        assert np.all(np.min(d, axis=1) <= TOL * np.abs(x)), a.omega / RPM
        assert np.all(np.min(d, axis=0) <= TOL * np.abs(y)), a.omega / RPM

import numpy as np
import pytest

from rotorlab.model.system import PeriodicMatrix, PeriodicSystem, ProbeMap
from rotorlab.solve.speed_results import probe_orders_from_harmonics


def _sys(frame, sign=1):
    eye = PeriodicMatrix.constant(np.eye(2))
    probes = (
        ProbeMap("y", 0.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),
        ProbeMap("z", 90.0, 0.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])),
    )
    return PeriodicSystem(
        frame, eye, PeriodicMatrix.zeros(2), eye, probes=probes, rotation_sign=sign
    )


@pytest.mark.parametrize("sign", [1, -1])
def test_rotating_static_deflection_is_1x_in_fixed_frame(sign):
    # a constant deflection eta0 in the rotating frame is a 1X orbit in the fixed frame
    system = _sys("rotating", sign)
    q0 = np.array([2e-5, 1e-5])
    orders = probe_orders_from_harmonics(system, {0: q0.astype(complex)})
    w, ts = 3.0, np.linspace(0, 2, 7)
    for t in ts:
        for name in ("y", "z"):
            p = next(p for p in system.probes if p.name == name)
            direct = system.probe_signal_rows(p, w, t) @ q0
            via = sum((X * np.exp(1j * m * w * t)).real for m, X in orders[name].items())
            assert via == pytest.approx(direct, abs=1e-15)
    assert set(orders["y"]) == {1}


def test_rotating_gravity_like_harmonics_give_0x_and_2x():
    system = _sys("rotating", 1)
    rng = np.random.default_rng(1)
    h = {}
    for n in (1, 3):
        v = rng.normal(size=2) + 1j * rng.normal(size=2)
        h[n], h[-n] = v, np.conj(v)
    orders = probe_orders_from_harmonics(system, h)
    assert set(orders["z"]) == {0, 2, 4}
    w = 2.0
    for t in np.linspace(0, 3, 9):
        q = sum(v * np.exp(1j * n * w * t) for n, v in h.items()).real
        for p in system.probes:
            direct = system.probe_signal_rows(p, w, t) @ q
            via = sum((X * np.exp(1j * m * w * t)).real for m, X in orders[p.name].items())
            assert via == pytest.approx(direct, abs=1e-13)

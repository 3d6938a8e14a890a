"""Generate the bundled sample recording recordings/sample_runup.mcap (deterministic).

    python analysis/make_sample_recording.py [--out recordings/sample_runup.mcap]

A stepped run-up of the thesis' Laval rig in its anisotropic elastic bearings
(Appendix F.1; analysis/models/laval2dof_aniso.toml): disk of m = 2.125 kg on a
massless non-circular shaft (L = 0.446 m, E = 2.1e11 Pa, I = 1.4082e-10 and
1.9576e-10 m^4, k = 48 E I / L^3, thesis eq. 3.4), each end in a bearing of
k_y = 11.52 kN/m, k_z = 93.3e3 kN/m (Table F.4) in series with the shaft,
unbalance m*eps with eps = 1 mm, gravity along +z, rotation positive about +x.

Model (fixed frame y, z; shaft angle theta, principal axes turned by theta)::

    m r'' + d r' + K_eff(theta) r = m eps Omega^2 [cos theta, sin theta] + m g [0, 1]
    K_eff = (I + K_s (2 K_b)^-1)^-1 K_s,   K_s(theta) = R(theta) diag(k_eta, k_zeta) R(theta)^T

K_eff has period pi in theta, so the steady response at constant Omega is periodic
and is found here by harmonic balance over orders -N..N (Hill's method written
out in numpy; gravity feeds the even orders, unbalance the odd ones). The external
damping d (the thesis does not give the rig's damping) is an assumption, chosen as
D = 3 % of the mean natural frequency so resonance amplitudes stay at a few mm.
Dwells whose periodic solution is unstable (Floquet multiplier > 1, computed by
integrating the homogeneous equation over one period with scipy) are skipped:
the rig cannot dwell there (thesis §4.3.4: 615-695, 760-820, 870-990 rpm measured).
Between dwells the speed ramps linearly and the response is taken quasi-steady
(harmonic coefficients interpolated in speed).

Measurement chain: two laser probes at the disk (y horizontal, z vertical),
5 kHz, 1 µm rms noise, 16-bit A/D over ±10 mm (samples are multiples of
20/65536 mm, stored in mm), a once-per-revolution keyphasor at theta = 2 pi k
(theta = 0 when the unbalance passes the mark), and the drive's speed signal at
10 Hz. The file is written with rotorlab's MCAP writer (profile v1).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

# --- the rig (thesis Appendix F.1, Tables F.1-F.4) -------------------------------------
M = 2.125  # kg, disk (Table F.2)
EPS = 1e-3  # m, unbalance eccentricity
L = 0.446  # m
E = 2.1e11  # Pa
I_ETA, I_ZETA = 1.4082e-10, 1.9576e-10  # m^4
K_ETA = 48 * E * I_ZETA / L**3  # N/m, stiffness along eta (bending about zeta), eq. 3.4
K_ZETA = 48 * E * I_ETA / L**3
KB_Y, KB_Z = 11520.0, 9.33e7  # N/m, each bearing (Table F.4)
G = 9.81  # m/s^2 along +z
OMEGA_AV = np.sqrt((K_ETA + K_ZETA) / (2 * M))
DAMPING_RATIO = 0.03  # assumption (see module docstring)
D_EXT = 2 * DAMPING_RATIO * M * OMEGA_AV  # N s/m

# --- the test ---------------------------------------------------------------------------
FS = 5000.0
DWELL_S = 3.0  # minimum dwell; at least DWELL_REVS revolutions
DWELL_REVS = 10
RAMP_S = 0.5
# 100 rpm steps plus the two gravitational resonances of the model (thesis §4.3.4: 330, 450 rpm)
SETPOINTS_RPM = np.sort(np.concatenate([np.arange(100.0, 1501.0, 100.0), [330.0, 450.0]]))
NOISE_M = 1e-6
LSB_MM = 20.0 / 65536  # 16-bit over ±10 mm
T0_NS = 1_768_471_200_000_000_000  # 2026-01-15T10:00:00Z
N_ORD = 11  # harmonic orders -N..N


def k_eff(theta: np.ndarray) -> np.ndarray:
    """Effective fixed-frame stiffness K_eff(theta), shape (..., 2, 2)."""
    c, s = np.cos(theta), np.sin(theta)
    R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    Ks = R @ np.diag([K_ETA, K_ZETA]) @ np.swapaxes(R, -1, -2)
    Cb = np.diag([1 / (2 * KB_Y), 1 / (2 * KB_Z)])
    return np.linalg.solve(np.eye(2) + Ks @ Cb, Ks)


def k_fourier(n_max: int) -> dict[int, np.ndarray]:
    """Fourier coefficients K_k of K_eff(theta) = sum_k K_k e^{i k theta}, |k| <= 2 n_max."""
    n = 128
    th = 2 * np.pi * np.arange(n) / n
    coef = np.fft.fft(k_eff(th), axis=0) / n
    return {k: coef[k % n] for k in range(-2 * n_max, 2 * n_max + 1)}


KK = k_fourier(N_ORD)


def harmonics(omega: float) -> np.ndarray:
    """Steady periodic response: X[n + N] (2-vector, m) with r = sum_n X_n e^{i n theta}."""
    orders = np.arange(-N_ORD, N_ORD + 1)
    size = 2 * orders.size
    A = np.zeros((size, size), complex)
    F = np.zeros(size, complex)
    for a, n in enumerate(orders):
        A[2 * a : 2 * a + 2, 2 * a : 2 * a + 2] += (
            -((n * omega) ** 2) * M + 1j * n * omega * D_EXT
        ) * np.eye(2)
        for b, p in enumerate(orders):
            A[2 * a : 2 * a + 2, 2 * b : 2 * b + 2] += KK[n - p]
    F[2 * N_ORD + 1] = M * G  # order 0, z
    F[2 * (N_ORD + 1)] = M * EPS * omega**2 / 2  # order +1: cos -> 1/2, sin -> -i/2
    F[2 * (N_ORD + 1) + 1] = -1j * M * EPS * omega**2 / 2
    F[2 * (N_ORD - 1)] = np.conj(F[2 * (N_ORD + 1)])
    F[2 * (N_ORD - 1) + 1] = np.conj(F[2 * (N_ORD + 1) + 1])
    return np.linalg.solve(A, F).reshape(-1, 2)


def floquet_max(omega: float) -> float:
    """Largest Floquet multiplier magnitude over one period pi/omega (homogeneous system)."""
    from scipy.integrate import solve_ivp

    def rhs(t, x):
        X = x.reshape(4, 4)
        r, v = X[:2], X[2:]
        acc = -(k_eff(np.array(omega * t)) @ r + D_EXT * v) / M
        return np.concatenate([v, acc]).ravel()

    sol = solve_ivp(rhs, (0.0, np.pi / omega), np.eye(4).ravel(), rtol=1e-9, atol=1e-12)
    return float(np.max(np.abs(np.linalg.eigvals(sol.y[:, -1].reshape(4, 4)))))


def speed_profile(setpoints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints (t_s, rpm) of the stepped run-up: ramp from 0, dwell, ramp, dwell ..."""
    t, rpm = [0.0], [0.0]
    for sp in setpoints:
        t.append(t[-1] + (1.0 if len(t) == 1 else RAMP_S))
        rpm.append(sp)
        t.append(t[-1] + max(DWELL_S, DWELL_REVS * 60.0 / sp))
        rpm.append(sp)
    return np.array(t), np.array(rpm)


def synthesize(setpoints: np.ndarray, seed: int = 20260115):
    """Samples (mm, quantized), keyphasor times (ns), speed channel (rpm) and the truth."""
    rng = np.random.default_rng(seed)
    tb, rb = speed_profile(setpoints)
    n = int(round(tb[-1] * FS))
    t = np.arange(n) / FS
    rpm = np.interp(t, tb, rb)
    omega = rpm * 2 * np.pi / 60
    theta = np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / FS)))
    grid = np.arange(0.0, 1501.0, 1.0)
    table = np.array([harmonics(max(w, 1e-3)) for w in grid * 2 * np.pi / 60])  # (g, 2N+1, 2)
    r = np.zeros((n, 2))
    for a, order in enumerate(range(-N_ORD, N_ORD + 1)):
        for j in range(2):
            xn = np.interp(rpm, grid, table[:, a, j].real) + 1j * np.interp(
                rpm, grid, table[:, a, j].imag
            )
            r[:, j] += (xn * np.exp(1j * order * theta)).real
    r += NOISE_M * rng.normal(size=r.shape)
    mm = np.clip(np.round(r * 1e3 / LSB_MM), -32768, 32767) * LSB_MM
    k = np.arange(1, int(theta[-1] / (2 * np.pi)) + 1)
    pulse_t = np.interp(2 * np.pi * k, theta, t)
    pulses_ns = T0_NS + np.round(pulse_t * 1e9).astype(np.int64)
    n_sp = int(tb[-1] * 10)
    speed = np.interp(np.arange(n_sp) / 10.0, tb, rb) + 0.5 * rng.normal(size=n_sp)
    return mm, pulses_ns, speed, table


def main(argv: list[str] | None = None) -> int:
    """Write the sample recording and print what it contains."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "recordings" / "sample_runup.mcap"))
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from rotorlab.io import Recording, write_recording

    stable = []
    for sp in SETPOINTS_RPM:
        mu = floquet_max(sp * 2 * np.pi / 60)
        print(
            f"{sp:6.0f} rpm: max |Floquet multiplier| = {mu:.4f}{'  UNSTABLE: skipped' if mu > 1 else ''}"
        )
        if mu <= 1:
            stable.append(sp)
    setpoints = np.array(stable)
    mm, pulses_ns, speed, _ = synthesize(setpoints)
    rec = Recording.from_arrays(
        probes={
            "disk_y": {
                "samples": mm[:, 0],
                "sample_rate_hz": FS,
                "direction_deg": 0.0,
                "axial_position_m": 0.223,
                "unit": "mm",
                "sensor": "laser (COLDMS), 16-bit A/D",
            },
            "disk_z": {
                "samples": mm[:, 1],
                "sample_rate_hz": FS,
                "direction_deg": 90.0,
                "axial_position_m": 0.223,
                "unit": "mm",
                "sensor": "laser (COLDMS), 16-bit A/D",
            },
        },
        tacho_times_s=pulses_ns / 1e9,
        speed_rpm=(speed, 10.0),
        metadata={
            "rig": "Laval rig, Univ. Kassel (thesis §4.3), anisotropic elastic bearings",
            "rotor_model": "laval2dof_aniso",
            "rotation_sense": "positive_x",
            "gravity_direction_deg": 90.0,
            "dwell_setpoints_rpm": [float(v) for v in setpoints],
            "notes": (
                "SYNTHETIC: harmonic-balance response of the 2-DOF Laval model (analysis/"
                "make_sample_recording.py), external damping D = 3 % assumed, unstable dwells "
                "skipped, quasi-steady ramps, 1 um rms noise, 16-bit A/D over +-10 mm"
            ),
            "extra": {"damping_N_s_per_m": D_EXT, "min_dwell_s": DWELL_S, "ramp_s": RAMP_S},
        },
        t0_s=T0_NS / 1e9,
    )
    out = write_recording(rec, args.out)
    print(
        f"wrote {out}: {out.stat().st_size / 1e6:.2f} MB, {mm.shape[0]} samples/probe, "
        f"{pulses_ns.size} pulses, dwells {[float(v) for v in setpoints]} rpm, d = {D_EXT:.3f} N s/m"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

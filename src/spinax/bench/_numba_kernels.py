"""Hand-written numba loops of RK4 and NO_SQUISH: the compiled-code yardstick.

Blocked, as measured fastest (docs/benchmarks.md): bodies in blocks of ``BLOCK`` (parallel
over blocks), the time loop outside the bodies of a block, so the innermost loop runs over
bodies with unit stride and vectorises (``fastmath``). 512-bit vectors need
``NUMBA_CPU_FEATURES`` set before numba loads (``enable_wide_vectors``). numba is an
optional benchmark dependency.
"""

import functools
import os

BLOCK = 256


def enable_wide_vectors() -> str | None:
    """Allow 512-bit vectors (``<host features>,-prefer-256-bit``) if numba is not loaded yet.

    Returns the feature string set, or None where it could not be (numba already imported,
    or llvmlite missing).
    """
    import sys

    if "numba" in sys.modules or "NUMBA_CPU_FEATURES" in os.environ:
        return os.environ.get("NUMBA_CPU_FEATURES")
    try:
        import llvmlite.binding as llvm
    except ImportError:
        return None
    features = llvm.get_host_cpu_features().flatten()
    if "+avx512f" not in features:
        return None
    os.environ["NUMBA_CPU_FEATURES"] = features + ",-prefer-256-bit"
    return os.environ["NUMBA_CPU_FEATURES"]


@functools.cache
def kernels():
    """``(rk4, no_squish)``: ``kernel(y (7, N), moments (3,), dt, steps)`` steps y in place."""
    import numba
    import numpy as np

    @numba.njit(fastmath=True, inline="always")
    def _vf(q0, q1, q2, q3, w1, w2, w3, i1, i2, i3):
        return (
            0.5 * (-q1 * w1 - q2 * w2 - q3 * w3),
            0.5 * (q0 * w1 + q2 * w3 - q3 * w2),
            0.5 * (q0 * w2 + q3 * w1 - q1 * w3),
            0.5 * (q0 * w3 + q1 * w2 - q2 * w1),
            (i2 - i3) * w2 * w3 / i1,
            (i3 - i1) * w3 * w1 / i2,
            (i1 - i2) * w1 * w2 / i3,
        )

    @numba.njit(fastmath=True, parallel=True)
    def rk4(y, moments, dt, steps):
        i1, i2, i3 = moments[0], moments[1], moments[2]
        n = y.shape[1]
        for b in numba.prange((n + BLOCK - 1) // BLOCK):
            lo, hi = b * BLOCK, min(n, (b + 1) * BLOCK)
            s = np.ascontiguousarray(y[:, lo:hi])
            for _ in range(steps):
                for j in range(hi - lo):
                    a0, a1, a2, a3, a4, a5, a6 = (
                        s[0, j],
                        s[1, j],
                        s[2, j],
                        s[3, j],
                        s[4, j],
                        s[5, j],
                        s[6, j],
                    )
                    k1 = _vf(a0, a1, a2, a3, a4, a5, a6, i1, i2, i3)
                    h = 0.5 * dt
                    k2 = _vf(
                        a0 + h * k1[0], a1 + h * k1[1], a2 + h * k1[2], a3 + h * k1[3],
                        a4 + h * k1[4], a5 + h * k1[5], a6 + h * k1[6], i1, i2, i3,
                    )  # fmt: skip
                    k3 = _vf(
                        a0 + h * k2[0], a1 + h * k2[1], a2 + h * k2[2], a3 + h * k2[3],
                        a4 + h * k2[4], a5 + h * k2[5], a6 + h * k2[6], i1, i2, i3,
                    )  # fmt: skip
                    k4 = _vf(
                        a0 + dt * k3[0], a1 + dt * k3[1], a2 + dt * k3[2], a3 + dt * k3[3],
                        a4 + dt * k3[4], a5 + dt * k3[5], a6 + dt * k3[6], i1, i2, i3,
                    )  # fmt: skip
                    w = dt / 6
                    b0 = a0 + w * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                    b1 = a1 + w * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
                    b2 = a2 + w * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
                    b3 = a3 + w * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])
                    scale = 1 / np.sqrt(b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3)
                    s[0, j], s[1, j], s[2, j], s[3, j] = (
                        b0 * scale,
                        b1 * scale,
                        b2 * scale,
                        b3 * scale,
                    )
                    s[4, j] = a4 + w * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4])
                    s[5, j] = a5 + w * (k1[5] + 2 * k2[5] + 2 * k3[5] + k4[5])
                    s[6, j] = a6 + w * (k1[6] + 2 * k2[6] + 2 * k3[6] + k4[6])
            y[:, lo:hi] = s

    @numba.njit(fastmath=True)
    def _rotor(k, delta, q, p, moments):
        # P_k x = x ⊗ [0, e_k] (Miller et al. 2002), k = 0, 1, 2
        if k == 0:
            pq = (-q[1], q[0], q[3], -q[2])
            pp = (-p[1], p[0], p[3], -p[2])
        elif k == 1:
            pq = (-q[2], -q[3], q[0], q[1])
            pp = (-p[2], -p[3], p[0], p[1])
        else:
            pq = (-q[3], q[2], -q[1], q[0])
            pp = (-p[3], p[2], -p[1], p[0])
        zeta = (
            delta * (p[0] * pq[0] + p[1] * pq[1] + p[2] * pq[2] + p[3] * pq[3]) / (4 * moments[k])
        )
        c, s = np.cos(zeta), np.sin(zeta)
        return (
            (
                c * q[0] + s * pq[0],
                c * q[1] + s * pq[1],
                c * q[2] + s * pq[2],
                c * q[3] + s * pq[3],
            ),
            (
                c * p[0] + s * pp[0],
                c * p[1] + s * pp[1],
                c * p[2] + s * pp[2],
                c * p[3] + s * pp[3],
            ),
        )

    @numba.njit(fastmath=True, parallel=True)
    def no_squish(y, moments, dt, steps):
        # Torque-free, so the kicks vanish and p = 2 q ⊗ [0, I ω] is kept across steps.
        n = y.shape[1]
        for b in numba.prange((n + BLOCK - 1) // BLOCK):
            lo, hi = b * BLOCK, min(n, (b + 1) * BLOCK)
            s = np.empty((8, hi - lo))
            for j in range(hi - lo):
                q0, q1, q2, q3 = y[0, lo + j], y[1, lo + j], y[2, lo + j], y[3, lo + j]
                l1, l2, l3 = (
                    moments[0] * y[4, lo + j],
                    moments[1] * y[5, lo + j],
                    moments[2] * y[6, lo + j],
                )
                s[0, j], s[1, j], s[2, j], s[3, j] = q0, q1, q2, q3
                s[4, j] = 2 * (-q1 * l1 - q2 * l2 - q3 * l3)
                s[5, j] = 2 * (q0 * l1 + q2 * l3 - q3 * l2)
                s[6, j] = 2 * (q0 * l2 + q3 * l1 - q1 * l3)
                s[7, j] = 2 * (q0 * l3 + q1 * l2 - q2 * l1)
            for _ in range(steps):
                for j in range(hi - lo):
                    q = (s[0, j], s[1, j], s[2, j], s[3, j])
                    p = (s[4, j], s[5, j], s[6, j], s[7, j])
                    q, p = _rotor(2, 0.5 * dt, q, p, moments)
                    q, p = _rotor(1, 0.5 * dt, q, p, moments)
                    q, p = _rotor(0, dt, q, p, moments)
                    q, p = _rotor(1, 0.5 * dt, q, p, moments)
                    q, p = _rotor(2, 0.5 * dt, q, p, moments)
                    for c in range(4):
                        s[c, j] = q[c]
                        s[4 + c, j] = p[c]
            for j in range(hi - lo):
                q0, q1, q2, q3 = s[0, j], s[1, j], s[2, j], s[3, j]
                p0, p1, p2, p3 = s[4, j], s[5, j], s[6, j], s[7, j]
                # I ω = ½ vec(q* ⊗ p)
                y[4, lo + j] = 0.5 * (q0 * p1 - p0 * q1 - q2 * p3 + q3 * p2) / moments[0]
                y[5, lo + j] = 0.5 * (q0 * p2 - p0 * q2 - q3 * p1 + q1 * p3) / moments[1]
                y[6, lo + j] = 0.5 * (q0 * p3 - p0 * q3 - q1 * p2 + q2 * p1) / moments[2]
                y[0, lo + j], y[1, lo + j], y[2, lo + j], y[3, lo + j] = q0, q1, q2, q3

    return rk4, no_squish

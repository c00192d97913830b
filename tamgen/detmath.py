"""Sine, cosine, logarithm and normal draws from IEEE-754 basic arithmetic only.

The stroke geometry (directions, wobble, bends, angle jitter) goes through
these instead of ``np.sin``/``math.cos``/``rng.normal``: numpy picks SIMD
transcendentals by CPU (the AVX-512 ``sin`` is not the AVX2 one), glibc picks
FMA variants of its scalar ``sin``/``log`` and OpenBLAS its ``dot`` kernels,
and any of them may round the last bit differently.  Additions,
multiplications, divisions, square roots and ``floor`` are exactly rounded on
every IEEE machine, so the same seed places the same strokes everywhere.

The numba kernels (``tamgen.kernels``) compile these very functions; run as
plain Python (``sin_cos`` also on numpy arrays) they give the same bits,
since every operation is one separately rounded IEEE operation, in the same
order, on either path.  Accuracy is a few units in the last place.
"""

from __future__ import annotations

import numpy as np

# Cody-Waite split of pi/2 (fdlibm's pio2_1 / pio2_1t): k * PIO2_HI is exact for |k| < 2**20.
PIO2_HI = 1.57079632673412561417e+00
PIO2_LO = 6.07710050650619224932e-11
TWO_OVER_PI = 6.36619772367581382433e-01
DEG = 1.74532925199432957692e-02  # pi / 180
TWO_PI = 6.28318530717958647693e+00
LN2_HI = 6.93147180369123816490e-01  # fdlibm's ln2_hi / ln2_lo
LN2_LO = 1.90821492927058770002e-10
SQRT_HALF = 7.07106781186547524401e-01

# Taylor coefficients: 1/n! with alternating signs, enough for |r| <= pi/4.
_S3, _S5, _S7 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0
_S9, _S11, _S13, _S15 = 1.0 / 362880.0, -1.0 / 39916800.0, 1.0 / 6227020800.0, \
    -1.0 / 1307674368000.0
_C2, _C4, _C6 = -0.5, 1.0 / 24.0, -1.0 / 720.0
_C8, _C10, _C12, _C14, _C16 = 1.0 / 40320.0, -1.0 / 3628800.0, 1.0 / 479001600.0, \
    -1.0 / 87178291200.0, 1.0 / 20922789888000.0


def sin_cos(x):
    """``(sin x, cos x)`` of a float or an array of floats, in radians."""
    k = np.floor(x * TWO_OVER_PI + 0.5)
    r = (x - k * PIO2_HI) - k * PIO2_LO
    r2 = r * r
    s = r + r * (r2 * (_S3 + r2 * (_S5 + r2 * (_S7 + r2 * (_S9 + r2 * (
        _S11 + r2 * (_S13 + r2 * _S15)))))))
    c = 1.0 + r2 * (_C2 + r2 * (_C4 + r2 * (_C6 + r2 * (_C8 + r2 * (
        _C10 + r2 * (_C12 + r2 * (_C14 + r2 * _C16)))))))
    q = k - 4.0 * np.floor(k * 0.25)
    # Quadrant q: multiplying by 0 or +-1 and adding a zero are exact, so this selects.
    a = 1.0 * (q == 0.0) - 1.0 * (q == 2.0)
    b = 1.0 * (q == 1.0) - 1.0 * (q == 3.0)
    return s * a + c * b, c * a - s * b


def sin_cos_deg(degrees):
    """``(sin, cos)`` of an angle in degrees."""
    return sin_cos(degrees * DEG)


def log(x):
    """Natural logarithm of a positive float (a scalar: the kernels' draws)."""
    # Scale into [sqrt(1/2), sqrt(2)) by exact powers of two.
    m, e = x, 0.0
    while m < SQRT_HALF:
        m *= 2.0
        e -= 1.0
    while m >= 2.0 * SQRT_HALF:
        m *= 0.5
        e += 1.0
    z = (m - 1.0) / (m + 1.0)
    z2 = z * z
    series = 1.0 + z2 * (1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (1.0 / 7.0 + z2 * (
        1.0 / 9.0 + z2 * (1.0 / 11.0 + z2 * (1.0 / 13.0 + z2 * (1.0 / 15.0 + z2 * (
            1.0 / 17.0 + z2 * (1.0 / 19.0 + z2 * (1.0 / 21.0))))))))))
    return e * LN2_HI + (2.0 * z * series + e * LN2_LO)

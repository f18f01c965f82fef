"""SplitMix64 pseudo-random stream, written so a C implementation reproduces it bit for bit.

The wave phases of an irregular sea come from this generator and from nothing else, so the
FMU (C, no Python at run time) and the Python model draw identical seas for the same seed.

The exact mapping seed -> uint64 stream -> phases (all arithmetic modulo 2**64 on uint64):

.. code-block:: c

    uint64_t state = seed;                       /* the seed itself is the initial state */
    uint64_t splitmix64_next(void) {
        uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        return z ^ (z >> 31);
    }
    /* k-th draw (k = 0, 1, ...), in [0, 1): the top 53 bits, exactly representable */
    double u = (double)(splitmix64_next() >> 11) * 0x1.0p-53;
    /* phase in [0, 2 pi): one IEEE multiplication by the double nearest 2 pi */
    double phase = 6.283185307179586 * u;

The k-th draw therefore only depends on the seed and k (state_k = seed + (k + 1) * golden),
which lets Python evaluate the stream vectorised. Component k of an irregular sea (ordered by
increasing frequency, see `bagwec.timedomain.waves.irregular_wave`) takes phase k.
"""

from __future__ import annotations

import numpy as np

GOLDEN_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
TWO_PI = 6.283185307179586  # the double nearest 2 pi (== 2 * math.pi exactly)
UINT64_MAX = 2**64 - 1

__all__ = ["splitmix64", "uniform_01", "random_phases", "TWO_PI"]


def _check_seed(seed: int) -> np.uint64:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer in [0, 2**64 - 1], got {seed!r}")
    if not 0 <= int(seed) <= UINT64_MAX:
        raise ValueError(f"seed must be in [0, 2**64 - 1], got {seed}")
    return np.uint64(int(seed))


def _check_count(count: int) -> int:
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
        raise ValueError(f"count must be a non-negative integer, got {count!r}")
    return int(count)


def splitmix64(seed: int, count: int) -> np.ndarray:
    """The first `count` outputs of SplitMix64 started from state `seed`.

    Parameters
    ----------
    seed : int
        Initial state, 0 <= seed < 2**64 [-].
    count : int
        Number of outputs [-].

    Returns
    -------
    numpy.ndarray of uint64, shape (count,)
        z_k = mix(seed + (k + 1) * 0x9E3779B97F4A7C15 mod 2**64), k = 0..count-1, with
        mix(z) = xorshift-multiply as in the module docstring.
    """
    state0 = _check_seed(seed)
    n = _check_count(count)
    with np.errstate(over="ignore"):
        z = np.arange(1, n + 1, dtype=np.uint64) * GOLDEN_GAMMA + state0
        z = (z ^ (z >> np.uint64(30))) * _MIX1
        z = (z ^ (z >> np.uint64(27))) * _MIX2
        z = z ^ (z >> np.uint64(31))
    return z


def uniform_01(seed: int, count: int) -> np.ndarray:
    """Uniform doubles in [0, 1): (z_k >> 11) * 2**-53 (exact, no rounding).

    Parameters
    ----------
    seed : int
        Initial SplitMix64 state [-].
    count : int
        Number of draws [-].

    Returns
    -------
    numpy.ndarray of float64, shape (count,)
    """
    z = splitmix64(seed, count) >> np.uint64(11)
    return z.astype(np.float64) * 2.0**-53


def random_phases(seed: int, count: int) -> np.ndarray:
    """Phases phi_k = TWO_PI * u_k in [0, 2 pi) [rad], u_k from `uniform_01`.

    Parameters
    ----------
    seed : int
        Initial SplitMix64 state [-].
    count : int
        Number of phases [-].

    Returns
    -------
    numpy.ndarray of float64, shape (count,)
        Phases [rad].
    """
    return TWO_PI * uniform_01(seed, count)

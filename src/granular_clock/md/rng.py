"""A portable random stream for the compiled engine: xoshiro256** (Blackman & Vigna).

numba's own ``np.random`` state cannot be saved, so a checkpointed run could not
resume bit for bit.  This generator keeps its whole state in a ``uint64[4]`` array
that lives in the engine state and in checkpoints.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_MASK64 = (1 << 64) - 1


def seed_state(seed: int, stream: int = 0) -> np.ndarray:
    """State ``uint64[4]`` from an integer seed, via splitmix64 (as the authors advise).

    ``stream`` separates independent streams drawn from one seed.
    """
    x = (int(seed) * 0x9E3779B97F4A7C15 + int(stream) * 0xD1B54A32D192ED03) & _MASK64
    words = []
    for _ in range(4):
        x = (x + 0x9E3779B97F4A7C15) & _MASK64
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
        words.append(z ^ (z >> 31))
    return np.array(words, dtype=np.uint64)


@numba.njit(cache=True, _nrt=False)
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@numba.njit(cache=True, _nrt=False)
def next_uint64(state):
    """Advance ``state`` (uint64[4], in place) and return the next 64 random bits."""
    s0 = state[0]
    s1 = state[1]
    s2 = state[2]
    s3 = state[3]
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    state[0] = s0
    state[1] = s1
    state[2] = s2
    state[3] = s3
    return result


@numba.njit(cache=True, _nrt=False)
def uniform_open(state):
    """Uniform double on the open interval (0, 1), 53 random bits."""
    bits = next_uint64(state) >> np.uint64(11)
    return (float(bits) + 0.5) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True, _nrt=False)
def standard_normal(state):
    """N(0, 1) by the Box--Muller transform (one value per call, the cosine branch)."""
    u1 = uniform_open(state)
    u2 = uniform_open(state)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)

"""The portable draw source: the same normals in Python and in the browser.

The chapters' figures and ensemble claims draw from NumPy's generator.  A
simulation running in the reader's browser cannot, so the browser front ends
(``course/sims/js/common.js``) and this module implement one small generator
identically, and a model asked for its *browser readouts* draws from it:

* **xoshiro128\\*\\*** (Blackman & Vigna, 2018): 128 bits of state in four
  32-bit words, one 32-bit output per step;
* **seeding**: the four state words are the MurmurHash3 finaliser (``fmix32``)
  of ``seed + k * 0x9E3779B9`` for ``k = 1 .. 4`` (mod 2^32), so nearby
  seeds give unrelated states and the state is never all zero;
* **uniforms** on [0, 1) with 53 random bits from two outputs,
  ``((a >> 5) * 2^26 + (b >> 6)) / 2^53``;
* **normals** by Box-Muller from two uniforms ``u1, u2``:
  ``sqrt(-2 ln(1 - u1)) * (cos, sin)(2 pi u2)``, the cosine returned first
  and the sine kept for the next call.

Everything is integer arithmetic mod 2^32 until the last two lines, which use
IEEE ``log``, ``sqrt``, ``cos`` and ``sin``; the two sides' libraries may
differ in the last bit of a transcendental, which is why the browser tests
compare real-valued readouts to a relative 1e-9 rather than bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

MASK = 0xFFFFFFFF
GOLDEN = 0x9E3779B9


def _rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & MASK


def fmix32(h: int) -> int:
    """MurmurHash3's 32-bit finaliser: a bijection on 32-bit words.

    Zero is its one fixed point that follows from the definition alone
    (shifts, xors and products of zero stay zero):

    >>> fmix32(0)
    0
    """
    h &= MASK
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & MASK
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & MASK
    h ^= h >> 16
    return h


def seed_state(seed: int) -> list[int]:
    """The four state words for an integer seed in [0, 2^32)."""
    if int(seed) != seed or not 0 <= seed <= MASK:
        raise ValueError(f"seed must be an integer in [0, 2**32); got {seed!r}")
    return [fmix32((int(seed) + k * GOLDEN) & MASK) for k in range(1, 5)]


class Xoshiro128:
    """xoshiro128** with the seeding, uniforms and normals described above.

    Parameters
    ----------
    seed : int, optional
        Integer in [0, 2^32).
    state : sequence of 4 int, optional
        Raw state words instead of a seed (for the reference test vectors).

    Examples
    --------
    >>> g = Xoshiro128(0)
    >>> 0.0 <= g.uniform() < 1.0
    True
    >>> g.standard_normal(3).shape
    (3,)
    """

    def __init__(self, seed: int = 0, state=None):
        s = list(state) if state is not None else seed_state(seed)
        if len(s) != 4 or not any(s):
            raise ValueError("state must be four 32-bit words, not all zero")
        self.s = [int(w) & MASK for w in s]
        self._spare = None

    def next_u32(self) -> int:
        """One 32-bit output; advances the state."""
        s = self.s
        result = (_rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 9) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = _rotl(s[3], 11)
        return result

    def uniform(self) -> float:
        """A double on [0, 1) with 53 random bits (two outputs)."""
        a = self.next_u32() >> 5
        b = self.next_u32() >> 6
        return (a * 67108864.0 + b) / 9007199254740992.0

    def normal(self) -> float:
        """One standard normal (Box-Muller; every second call is free)."""
        if self._spare is not None:
            v, self._spare = self._spare, None
            return v
        u1 = self.uniform()
        u2 = self.uniform()
        rad = math.sqrt(-2.0 * math.log(1.0 - u1))
        ang = 2.0 * math.pi * u2
        self._spare = rad * math.sin(ang)
        return rad * math.cos(ang)

    def standard_normal(self, size=None):
        """NumPy-style: a float for ``size=None``, else an ndarray of that length.

        The models call ``rng.standard_normal(k)``; this method lets them
        take a :class:`Xoshiro128` where they take a ``numpy`` generator.
        """
        if size is None:
            return self.normal()
        n = int(np.prod(size))
        return np.array([self.normal() for _ in range(n)], dtype=float).reshape(size)

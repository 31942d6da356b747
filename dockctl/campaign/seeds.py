"""Cases' noise seeds, many at once: `SeedSequence(seed, spawn_key=(i,)).generate_state(1,
np.uint64)[0]` for an array of indices i, as numpy computes it (O'Neill's seed_seq hash, in
32-bit words), but in a few array operations rather than a SeedSequence object a case (about
30 us each: a million cases' worth is half a minute of one core).

The hash's constants evolve the same way whatever the words it mixes (each hashmix multiplies
them), so that only the words are arrays; campaign.cases.case_seed is the definition this
agrees with, bit for bit (tests/test_campaign.py).
"""

from __future__ import annotations

import numpy as np

POOL_SIZE = 4
INIT_A, MULT_A = 0x43B0D7E5, 0x931E8875
INIT_B, MULT_B = 0x8B51F9DD, 0x58F38DED
MIX_MULT_L, MIX_MULT_R = 0xCA01F9DD, 0x4973F715
XSHIFT = 16
MASK32 = 0xFFFFFFFF
U32 = np.uint32


def _words(n: int) -> list[int]:
    """A non-negative integer as numpy's SeedSequence takes it: its 32-bit words, lowest
    first (0 is one word)."""
    out = [n & MASK32]
    n >>= 32
    while n:
        out.append(n & MASK32)
        n >>= 32
    return out


class _Hash:
    """The hash constant of one pass (a Python integer: the same for every case)."""

    def __init__(self, init: int, mult: int):
        self.value, self.mult = init, mult

    def mix(self, v: np.ndarray) -> np.ndarray:
        """hashmix: v xor the constant, times the constant after it steps, xor-shifted."""
        v = v ^ U32(self.value)
        self.value = (self.value * self.mult) & MASK32
        v = v * U32(self.value)
        return v ^ (v >> U32(XSHIFT))


def _mix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    r = U32(MIX_MULT_L) * x - U32(MIX_MULT_R) * y
    return r ^ (r >> U32(XSHIFT))


def spawned_seeds(seed: int, indices: np.ndarray) -> np.ndarray:
    """The 64-bit seed of each index's child of SeedSequence(seed), (N,) uint64."""
    i = np.asarray(indices, dtype=np.int64)
    if len(i) and (i.min() < 0 or i.max() > MASK32):
        raise ValueError("a spawn index beyond 32 bits")
    run = _words(seed)
    run += [0] * (POOL_SIZE - len(run))  # padded to the pool when a spawn key follows
    n = len(i)
    entropy = [np.full(n, w, U32) for w in run] + [i.astype(U32)]
    with np.errstate(over="ignore"):
        h = _Hash(INIT_A, MULT_A)
        pool = [h.mix(entropy[k]) for k in range(POOL_SIZE)]
        for src in range(POOL_SIZE):
            for dst in range(POOL_SIZE):
                if src != dst:
                    pool[dst] = _mix(pool[dst], h.mix(pool[src]))
        for word in entropy[POOL_SIZE:]:
            for dst in range(POOL_SIZE):
                pool[dst] = _mix(pool[dst], h.mix(word))
        g = _Hash(INIT_B, MULT_B)
        lo, hi = g.mix(pool[0]), g.mix(pool[1])  # the state's two words, lowest first
    return lo.astype(np.uint64) | (hi.astype(np.uint64) << np.uint64(32))

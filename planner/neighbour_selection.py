"""Choosing a query's neighbours among the members its ball found: the k nearest, ties
at the k-th distance taken in insertion order, returned in insertion order (what a
stable sort's first k are, which plans depend on), in linear time.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: at most this many bits of a position sorted per pass of a radix sort
RADIX_BITS = 11
#: values per bucket, on average, of a k-th smallest's search
BUCKET_SIZE = 4
#: beyond every member's position
NO_POSITION = 2**62


@njit("float64(float64)", cache=True)
def square_bound(r: float) -> float:
    """A bound above every square whose root is r or less (round-off, tiny r)."""
    return r * r * (1 + 1e-12) + 1e-300


@njit("void(int64[::1], int64, int64, int64)", cache=True)
def radix_sort(pos: np.ndarray, found: int, passes: int, bits: int) -> None:
    """Sort pos[:found] (values below 2^(passes bits)): least significant digit first,
    `bits` bits a pass, each pass a stable counting sort."""
    digits = 1 << bits
    source, target = pos, np.empty(found, dtype=np.int64)
    for shift in range(0, passes * bits, bits):
        at = np.zeros(digits + 1, dtype=np.int64)
        for i in range(found):
            at[((source[i] >> shift) & (digits - 1)) + 1] += 1
        for c in range(digits):
            at[c + 1] += at[c]
        for i in range(found):
            digit = (source[i] >> shift) & (digits - 1)
            target[at[digit]] = source[i]
            at[digit] += 1
        source, target = target, source
    if passes % 2:
        pos[:found] = source[:found]


@njit("void(int64[::1], int64)", cache=True)
def sort_positions(pos: np.ndarray, found: int) -> None:
    """Sort pos[:found] (distinct positions): by marks over the positions up to the
    largest where that is cheaper than a radix sort (both linear; the compiler's sort is
    several times slower than either on a large tree's Near set)."""
    top = pos[:found].max() + 1
    bits = int(np.ceil(np.log2(top + 1)))
    passes = -(-bits // RADIX_BITS)
    if top > passes * (2 * found + 2 ** -(-bits // passes)):
        radix_sort(pos, found, passes, -(-bits // passes))
        return
    marked = np.zeros(top, dtype=np.bool_)
    for i in range(found):
        marked[pos[i]] = True
    m = 0
    for p in range(top):
        if marked[p]:
            pos[m] = p
            m += 1


@njit("Tuple((float64, int64, int64))(float64[::1], int64, int64)", cache=True)
def kth_smallest(values: np.ndarray, found: int, k: int) -> tuple[float, int, int]:
    """The k-th smallest (from 0) of values[:found] (not negative, no NaN), and how many
    of them are less than it and how many equal: through buckets over 0 .. the largest
    (monotone in the value), then a sort of only the one bucket that holds it (and every
    value equal to it): no data-dependent branch per value, unlike a quickselect (the
    compiler's np.partition is several times slower on a large tree's Near set)."""
    top = 0.0
    for i in range(found):
        top = max(top, values[i])
    buckets = max(found // BUCKET_SIZE, 1)
    scale = buckets / top if top > 0.0 else 0.0
    if not math.isfinite(scale):  # (all the values far below 1e-300: one bucket)
        scale = 0.0
    count = np.zeros(buckets + 1, dtype=np.int64)
    for i in range(found):
        count[min(int(values[i] * scale), buckets)] += 1
    bucket = below = 0
    while below + count[bucket] <= k:
        below += count[bucket]
        bucket += 1
    chosen = np.empty(count[bucket])
    m = 0
    for i in range(found):
        if min(int(values[i] * scale), buckets) == bucket:
            chosen[m] = values[i]
            m += 1
    chosen.sort()
    kth = chosen[k - below]
    less, ties = below, 0
    for value in chosen:
        less += value < kth
        ties += value == kth
    return kth, less, ties


@njit("Tuple((int64, float64))(int64[::1], float64[::1], int64, int64)", cache=True)
def first_k_in_order(pos: np.ndarray, dist: np.ndarray, found: int, k: int
                      ) -> tuple[int, float]:
    """Of the `found` candidates at positions `pos` (distinct; ascending unless they come
    from the grid's cells) and squared distances `dist`: the k nearest, ties at the k-th
    distance taken in position order (a stable sort's first k), their positions moved
    to the front in position order. Returns how many, and the k-th distance (-1 if
    fewer than k)."""
    kth = -1.0
    if k <= 0:
        found = 0
    elif k == 1 and found:  # (Nearest: one pass, then the roots of the least squares)
        least = dist[:found].min()
        kth = math.sqrt(least)
        bound = square_bound(kth)
        best = NO_POSITION
        for i in range(found):
            if dist[i] <= bound and pos[i] < best and math.sqrt(dist[i]) == kth:
                best = pos[i]
        pos[0], dist[0] = best, kth
        found = 1
    else:
        for i in range(found):
            dist[i] = math.sqrt(dist[i])
        if found >= k:
            kth, less, ties = kth_smallest(dist, found, k - 1)
            last_tie = NO_POSITION  # the last tie taken (all, unless more tie than taken)
            if ties > k - less:
                tie_pos = np.sort(pos[:found][dist[:found] == kth])
                last_tie = tie_pos[k - less - 1]
            m = 0
            for i in range(found):  # (moved always, counted if taken: no branch to miss)
                pos[m] = pos[i]
                dist[m] = dist[i]
                m += (dist[i] < kth) | ((dist[i] == kth) & (pos[i] <= last_tie))
            found = m
    for i in range(1, found):
        if pos[i] < pos[i - 1]:  # (from the grid's cells)
            sort_positions(pos, found)
            break
    return found, kth

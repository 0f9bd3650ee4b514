"""P-Search*: motion-primitive RRT* on the union of the primitives' image spaces (numpy only)."""

from planner.kernel_cache import key_numba_cache

key_numba_cache()  # before any kernel is defined

"""The C heap of slcompile's own worker processes: kept from shrinking between solver batches.

A batch of signs allocates and frees arrays of megabytes.  glibc gives the top of its heap back
to the system whenever more than a few megabytes there are free, so the next batch touches
fresh pages again.  With ``M_TOP_PAD`` the heap keeps a margin free at its top instead: on the
dev dictionary with ``batch --jobs 2`` the page faults went from about 210,000 to 73,000 and
the system time from 0.95 s to 0.7 s (``bench/batch.py``), for 25 to 35 MB more at the peak
with 1,000 entries (pages stay resident only where they were touched).  Only processes that
slcompile forks for its own work are tuned (the caller's process is left as it is); where the
C library has no ``mallopt`` (not glibc), nothing changes.
"""

from __future__ import annotations

import ctypes

TOP_PAD_BYTES = 64 << 20
"""What the heap keeps free at its top (glibc's ``M_TOP_PAD``).  On the dev dictionary, with
``--jobs 2`` (set for the whole process), 64 MB gave about 85,000 page faults; 16 MB more than
none (about 340,000 against 200,000), 32 MB 95,000 and 128 MB 77,000."""
_M_TOP_PAD = -2
"""glibc's <malloc.h> number of the setting."""


def keep_heap_top(pad: int = TOP_PAD_BYTES) -> bool:
    """Have this process's C heap keep ``pad`` bytes free at its top; whether it took."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # no C library by that name, or not glibc
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return mallopt(_M_TOP_PAD, pad) == 1

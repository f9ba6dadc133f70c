"""The C heap of slcompile's own worker processes: kept from shrinking between solver batches.

A batch of signs allocates and frees arrays of megabytes.  glibc gives the top of its heap back
to the system whenever more than a few megabytes there are free, so the next batch touches
fresh pages again: on the dev dictionary with ``batch --jobs 2``, some 120,000 page faults,
about 0.2 s of the workers' system time (``bench/batch.py``).  With ``M_TOP_PAD`` the heap keeps
a margin free at its top instead; pages stay resident only where they were touched, so the
peak memory barely moves (264 MB against 269 MB).  Only processes that slcompile forks for its
own work are tuned (the caller's process is left as it is); where the C library has no
``mallopt`` (not glibc), nothing changes.
"""

from __future__ import annotations

import ctypes

TOP_PAD_BYTES = 64 << 20
"""What the heap keeps free at its top (glibc's ``M_TOP_PAD``).  On the dev dictionary, with
``--jobs 2``, 64 MB took the page faults from about 200,000 to 85,000; 16 MB gave more than
none (about 340,000), 32 MB 95,000 and 128 MB 77,000."""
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

"""The worker heap setting (slcompile.native.heap): taken by glibc, a no-op elsewhere."""

import platform

from slcompile.native.heap import TOP_PAD_BYTES, keep_heap_top


def test_the_heap_keeps_its_top_where_the_c_library_is_glibc():
    assert keep_heap_top(TOP_PAD_BYTES) is (platform.libc_ver()[0] == "glibc")

"""A viper function, compiled by tests/test_mpycross_armv6m.py for each architecture (as ``vip``)."""

import micropython


@micropython.viper
def add(a: int, b: int) -> int:
    return a + b

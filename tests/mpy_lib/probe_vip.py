"""Import the compiled ``vip`` (tests/test_mpycross_armv6m.py puts its folder on MICROPYPATH) and
print ``vip.add(2, 3)``."""

import vip

print(vip.add(2, 3))

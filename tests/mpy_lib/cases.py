"""One case of a test's MicroPython probe (``cases_*.py`` here): ``micropython -m cases_x CASE
'{json}'`` calls the probe's function CASE with the JSON object's keys as keyword arguments and
prints what it returns as one JSON line (tests/conftest.py ``run_case``). A ``-`` for the JSON
reads it from stdin, to its end (the port stops on an argument longer than 255 bytes). A probe
ends with::

    if __name__ == "__main__":
        cases.main(globals())
"""

import json
import sys

import micropython


def main(namespace):
    name = sys.argv[1]
    text = sys.argv[2] if len(sys.argv) > 2 else "{}"
    kw = json.loads(sys.stdin.read() if text == "-" else text)
    print(json.dumps(namespace[name](**kw)))


def allocates_nothing(fn):
    """True when ``fn()`` runs under ``micropython.heap_lock()`` (it raises MemoryError if it
    allocates). Run it once before, so that what its first call sets up is not counted."""
    micropython.heap_lock()
    try:
        fn()
        return True
    except MemoryError:
        return False
    finally:
        micropython.heap_unlock()


def locked_acquire(sc):
    """The prepared scanner ``sc``'s revolution with the heap locked (any allocation raises
    MemoryError): 'no-alloc' or 'alloc'."""
    return 'no-alloc' if allocates_nothing(sc.acquire) else 'alloc'


class Nowhere:
    """A board's output stream that keeps nothing: every frame written, none kept (a case's
    stdout carries its answer)."""

    def write(self, buf, off, n):
        return n

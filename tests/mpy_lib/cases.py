"""One case of a test's MicroPython probe (``cases_*.py`` here): ``micropython -m cases_x CASE
'{json}'`` calls the probe's function CASE with the JSON object's keys as keyword arguments and
prints what it returns as one JSON line (tests/conftest.py ``run_case``). A ``-`` for the JSON
reads it from stdin (large parameters: the port takes long arguments badly). A probe ends with::

    if __name__ == "__main__":
        cases.main(globals())
"""

import json
import sys


def main(namespace):
    name = sys.argv[1]
    text = sys.argv[2] if len(sys.argv) > 2 else "{}"
    kw = json.loads(sys.stdin.read() if text == "-" else text)
    print(json.dumps(namespace[name](**kw)))

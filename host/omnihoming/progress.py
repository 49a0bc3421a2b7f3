"""Progress on long work, one way for the whole package: a tqdm bar on stderr when stderr is a
terminal, nothing when it is piped, and (a command's ``--json`` turns it on) one JSON event a line
on stderr for a script to follow.

* ``with task("reading scan files", total=400) as t: ... t.update()`` — one piece of work;
* ``with stage("step 2"):`` — a label put before every task inside it ("step 2: scan 25%"), so
  that a scan inside ``go``'s second step says which step it belongs to;
* ``events(True)`` — the command's ``--json``: each task reports ``{"event": "progress", "task":
  "step 2: scan", "done": 25, "total": 100, "unit": "%"}`` at its start, at most every
  ``EVENT_EVERY_S`` while it runs and at its end (``"end": true``), on stderr (stdout keeps the
  result alone).

Results never go through here: stdout stays the command's result.
"""

import json
import sys
import threading
import time
from contextlib import contextmanager

#: The shortest interval between two JSON events of one task (seconds).
EVENT_EVERY_S = 1.0

_state = threading.local()
_json_events = [False]


def events(on):
    """Turn the JSON event stream on (a command's ``--json``) or off."""
    _json_events[0] = bool(on)


def _labels():
    if not hasattr(_state, "labels"):
        _state.labels = []
    return _state.labels


@contextmanager
def stage(label):
    """Label every task started inside the block with ``label`` (nested labels are joined)."""
    labels = _labels()
    labels.append(label)
    try:
        yield
    finally:
        labels.pop()


def _stream():
    return sys.__stderr__ if sys.stderr is None else sys.stderr


def _is_terminal(stream):
    try:
        return stream.isatty()
    except (AttributeError, ValueError, OSError):
        return False


class Task:
    """One piece of work with a known ``total`` (or None): ``update(n)`` adds, ``set(done)`` sets;
    ``close()`` (or the end of its ``with`` block) clears its bar or sends its last event."""

    def __init__(self, name, total=None, unit="", leave=False):
        self.name = ": ".join(_labels() + [name])
        self.total = total
        self.unit = unit
        self.n = 0
        self._bar = None
        self._json = False
        self._last_event = 0.0
        stream = _stream()
        if _is_terminal(stream):
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit=unit or "it", desc=self.name, file=stream,
                             leave=leave, dynamic_ncols=True)
        elif _json_events[0]:
            self._json = True
            self._event(force=True)

    def _event(self, force=False, end=False):
        now = time.monotonic()
        if not force and now - self._last_event < EVENT_EVERY_S:
            return
        self._last_event = now
        doc = {"event": "progress", "task": self.name, "done": self.n, "total": self.total,
               "unit": self.unit}
        if end:
            doc["end"] = True
        try:
            stream = _stream()
            stream.write(json.dumps(doc) + "\n")
            stream.flush()
        except (OSError, ValueError):  # stderr gone: progress is not worth failing for
            self._json = False

    def update(self, n=1):
        self.set(self.n + n)

    def set(self, done):
        step = done - self.n
        self.n = done
        if self._bar is not None:
            self._bar.update(step)
        elif self._json:
            self._event()

    def write(self, text):
        """A line of chatter on stderr that does not tear the bar."""
        if self._bar is not None:
            self._bar.write(text, file=_stream())
        else:
            print(text, file=_stream())

    def close(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self._json:
            self._event(force=True, end=True)
            self._json = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def task(name, total=None, unit="", leave=False):
    """A :class:`Task` named ``name`` (after the labels of the stages it runs in)."""
    return Task(name, total, unit, leave)


def tracked(items, name, unit=""):
    """``items`` (a sequence) yielded one by one, the task advancing after each."""
    with task(name, total=len(items), unit=unit) as t:
        for item in items:
            yield item
            t.update()

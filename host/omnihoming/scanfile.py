"""Scan files, format ``omniscan/1`` (JSON): read, check, write (docs/METHOD.md "Scan file").

A file holds raw profiles (intensity every ``intensity_step_deg``, sonar range every
``range_step_deg``), features, or both; when features are absent they are extracted from the raw
profiles with the firmware's own edge-detection module, so the host and the board agree. A malformed
file raises ``BadInput`` naming the file and the field; unknown keys are ignored.
"""

import json
import math
import os
import stat
from dataclasses import dataclass, field, fields

from omnihoming import units
from omnihoming.errors import BadInput, error_for_os_error
from omnihoming.fw import edges

FORMAT = "omniscan/1"
#: ``range.max_mm`` of a file that does not say: the sonar's 10 m (docs/METHOD.md "Units").
DEFAULT_MAX_MM = 10000

# --- what a scan file may be (refused beyond, naming the limit) --------------------------------
#: Bytes in a file: a raw scan at the finest steps below with every feature fits in a fraction.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Intensity samples per revolution (a 0.01 degree step) and at least 16 (the edge detector's).
MAX_INTENSITY_SAMPLES, MIN_INTENSITY_SAMPLES = 36000, 16
#: Range samples per revolution (a 0.1 degree step).
MAX_RANGE_SAMPLES = 3600
#: Features in one scan (the edge detector's largest capacity).
MAX_FEATURES = 4096
#: |g|, |i_l|, |i_r| in sigma units: the wire carries them as int16 in 1/256 sigma.
MAX_SIGMA = 128.0
#: |meta.pose| coordinates in mm (as for --pose).
MAX_POSE_MM = 1_000_000_000


@dataclass(frozen=True)
class Feature:
    """One vertical edge seen in a scan, in degrees, mm and σ (normalised-intensity) units."""

    theta_deg: float  # bearing θ̂, [0, 360)
    r_mm: float  # sonar range at θ̂; 0 = no echo
    g: float  # signed intensity gradient at the edge, σ per degree
    i_l: float  # mean normalised intensity between the previous edge and this one, σ
    i_r: float  # ... between this edge and the next, σ
    wc_deg: float  # width of the constant-range region containing θ̂
    wm_deg: float  # θ̂ minus the centre of that region
    wsl_deg: float  # gap to the previous edge
    wsr_deg: float  # gap to the next edge

    @classmethod
    def from_record(cls, record):
        """Convert an integer record of ``edges.extract`` / the wire (PROTOCOL feature record)."""
        theta_cdeg, r_mm, g_q8, i_l_q8, i_r_q8, wc_ddeg, wm_ddeg, wsl_ddeg, wsr_ddeg = record
        q8, w = units.Q8_ONE, units.W_PER_DEG
        return cls(
            theta_deg=theta_cdeg / units.THETA_PER_DEG,
            r_mm=float(r_mm),
            g=g_q8 / q8,
            i_l=i_l_q8 / q8,
            i_r=i_r_q8 / q8,
            wc_deg=wc_ddeg / w,
            wm_deg=wm_ddeg / w,
            wsl_deg=wsl_ddeg / w,
            wsr_deg=wsr_ddeg / w,
        )

    def to_dict(self):
        return {f.name: _round(getattr(self, f.name)) for f in fields(self)}


@dataclass
class Scan:
    """One 360° scan: raw profiles (or None), features (or None), and free-form metadata."""

    intensity: list | None = None
    intensity_step_deg: float = 0.1
    ranges_mm: list | None = None
    range_step_deg: float = 1.0
    max_mm: int = DEFAULT_MAX_MM
    features: list | None = None
    meta: dict = field(default_factory=dict)

    def true_position_mm(self):
        """(x_mm, y_mm) from ``meta.pose`` when the file carries a true pose (simulation), else None."""
        pose = self.true_pose()
        return None if pose is None else pose[:2]

    def true_pose(self):
        """(x_mm, y_mm, heading_deg) from ``meta.pose`` when the file carries a true pose
        (simulation), else None. The heading is the world bearing of the scanner's index mark (ccw),
        0 when the pose has none; so a bearing θ in this scan is θ + heading in the world."""
        pose = self.meta.get("pose") if isinstance(self.meta, dict) else None
        if isinstance(pose, dict) and _is_number(pose.get("x_mm")) and _is_number(pose.get("y_mm")):
            h = pose.get("heading_deg", 0.0)
            return float(pose["x_mm"]), float(pose["y_mm"]), float(h) % 360.0 if _is_number(h) else 0.0
        return None


def extract_features(scan, path="<scan>"):
    """Features from the scan's raw profiles with the firmware's own edge detection."""
    try:
        records = edges.extract(list(scan.intensity), list(scan.ranges_mm))
    except ValueError as exc:  # the edge detector refuses the profiles' sizes
        raise BadInput("%s: fields 'intensity.samples' and 'range.samples_mm' cannot be used for "
                       "edge detection: %s" % (path, exc)) from None
    return [Feature.from_record(tuple(rec)) for rec in records]


# --- reading --------------------------------------------------------------------------------------


def _is_number(v):
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer beyond any float
        return False


class _Checker:
    def __init__(self, path):
        self.path = path

    def fail(self, where, why):
        raise BadInput("%s: field '%s': %s" % (self.path, where, why))

    def obj(self, value, where):
        if not isinstance(value, dict):
            self.fail(where, "expected an object, got %s" % _kind(value))
        return value

    def number(self, value, where, lo=None, hi=None, integer=False):
        if not _is_number(value):
            self.fail(where, "expected a finite number, got %s" % _kind(value))
        if integer and not (isinstance(value, int) or float(value).is_integer()):
            self.fail(where, "expected an integer, got %r" % value)
        if lo is not None and value < lo:
            self.fail(where, "%r is below %r" % (value, lo))
        if hi is not None and value > hi:
            self.fail(where, "%r is above %r" % (value, hi))
        return int(value) if integer else float(value)

    def step(self, value, where, max_n, min_n=1):
        step = self.number(value, where, lo=360.0 / max_n, hi=360.0 / min_n)
        n = 360.0 / step
        if abs(n - round(n)) > 1e-6:
            self.fail(where, "360 is not a whole multiple of %r" % step)
        return step, int(round(n))

    def samples(self, value, where, n, lo, hi):
        if not isinstance(value, list):
            self.fail(where, "expected a list, got %s" % _kind(value))
        if len(value) != n:
            self.fail(where, "expected %d samples (360 / step), got %d" % (n, len(value)))
        if value and set(map(type, value)) == {int} and lo <= min(value) and max(value) <= hi:
            return list(value)  # whole numbers in range, as every writer writes them: checked at C speed
        for i, v in enumerate(value):  # else the first sample that is not, named
            self.number(v, "%s[%d]" % (where, i), lo=lo, hi=hi, integer=True)
        return [int(v) for v in value]


def _kind(value):
    if value is None:
        return "null"
    shown = repr(value)
    if len(shown) > 24:
        shown = shown[:12] + "..." + shown[-6:] + " (%d characters)" % len(shown)
    return {bool: "a boolean", str: "a string", list: "a list", dict: "an object"}.get(
        type(value), "%s %s" % (type(value).__name__, shown))


def _parse_feature(chk, raw, where, max_mm):
    chk.obj(raw, where)
    bounds = {
        "theta_deg": (0.0, 360.0), "r_mm": (0.0, max_mm), "g": (-MAX_SIGMA, MAX_SIGMA),
        "i_l": (-MAX_SIGMA, MAX_SIGMA), "i_r": (-MAX_SIGMA, MAX_SIGMA), "wc_deg": (0.0, 360.0),
        "wm_deg": (-180.0, 180.0), "wsl_deg": (0.0, 360.0), "wsr_deg": (0.0, 360.0),
    }
    values = {}
    for name, (lo, hi) in bounds.items():
        v = raw.get(name)
        if type(v) in (int, float) and lo <= v <= hi:  # (finite bounds: nan and inf fail them)
            values[name] = float(v)
            continue
        if name not in raw:
            chk.fail("%s.%s" % (where, name), "missing")
        values[name] = chk.number(raw[name], "%s.%s" % (where, name), lo=lo, hi=hi)
    if values["theta_deg"] >= 360.0:
        chk.fail("%s.theta_deg" % where, "must be < 360")
    return Feature(**values)


def parse_scan(doc, path="<scan>"):
    """A ``Scan`` from a decoded JSON document; ``BadInput`` naming the field when malformed."""
    chk = _Checker(path)
    chk.obj(doc, "(top level)")
    if "format" not in doc:
        chk.fail("format", "missing (expected %r)" % FORMAT)
    if doc["format"] != FORMAT:
        chk.fail("format", "expected %r, got %r" % (FORMAT, doc["format"]))
    scan = Scan()
    if "intensity" in doc and doc["intensity"] is not None:
        block = chk.obj(doc["intensity"], "intensity")
        if "step_deg" not in block:
            chk.fail("intensity.step_deg", "missing")
        scan.intensity_step_deg, n = chk.step(block["step_deg"], "intensity.step_deg",
                                              MAX_INTENSITY_SAMPLES, MIN_INTENSITY_SAMPLES)
        if "samples" not in block:
            chk.fail("intensity.samples", "missing")
        scan.intensity = chk.samples(block["samples"], "intensity.samples", n, 0, 65535)
    if "range" in doc and doc["range"] is not None:
        block = chk.obj(doc["range"], "range")
        if "step_deg" not in block:
            chk.fail("range.step_deg", "missing")
        scan.range_step_deg, n = chk.step(block["step_deg"], "range.step_deg", MAX_RANGE_SAMPLES)
        scan.max_mm = chk.number(block.get("max_mm", DEFAULT_MAX_MM), "range.max_mm", lo=1, hi=65535,
                                 integer=True)
        if "samples_mm" not in block:
            chk.fail("range.samples_mm", "missing")
        scan.ranges_mm = chk.samples(block["samples_mm"], "range.samples_mm", n, 0, scan.max_mm)
    if "meta" in doc and doc["meta"] is not None:
        scan.meta = chk.obj(doc["meta"], "meta")
        pose = scan.meta.get("pose")
        if pose is not None:
            chk.obj(pose, "meta.pose")
            for key in ("x_mm", "y_mm", "heading_deg"):
                if key in pose:
                    chk.number(pose[key], "meta.pose.%s" % key, lo=-MAX_POSE_MM, hi=MAX_POSE_MM)
    if "features" in doc and doc["features"] is not None:
        raw = doc["features"]
        if not isinstance(raw, list):
            chk.fail("features", "expected a list, got %s" % _kind(raw))
        if len(raw) > MAX_FEATURES:
            chk.fail("features", "%d features: at most %d allowed" % (len(raw), MAX_FEATURES))
        scan.features = [_parse_feature(chk, f, "features[%d]" % i, scan.max_mm)
                         for i, f in enumerate(raw)]
    else:
        if scan.intensity is None or scan.ranges_mm is None:
            chk.fail("features", "missing, and the raw profiles ('intensity' and 'range') needed "
                     "to extract them are not both present")
        scan.features = extract_features(scan, path)
    return scan


def load_scan(path):
    """Read an ``omniscan/1`` file; ``BadInput`` (naming the file and field) when it is unusable.

    At most ``MAX_FILE_BYTES`` are read: a longer file (or an endless one, /dev/zero) is refused
    naming the limit, before it is parsed.
    """
    try:
        with open(path, "rb") as fh:
            text = fh.read(MAX_FILE_BYTES + 1)
    except IsADirectoryError:
        raise BadInput("%s: cannot read: it is a directory" % path) from None
    except OSError as exc:
        raise BadInput("%s: cannot read: %s" % (path, exc.strerror or exc)) from None
    if len(text) > MAX_FILE_BYTES:
        raise BadInput("%s: larger than a scan file may be (%d MiB)"
                       % (path, MAX_FILE_BYTES // (1024 * 1024)))
    try:
        doc = json.loads(text.decode("utf-8"), parse_constant=_reject_constant,
                         parse_int=_parse_int)
    except UnicodeDecodeError as exc:
        raise BadInput("%s: not UTF-8 text (byte %d)" % (path, exc.start)) from None
    except json.JSONDecodeError as exc:
        raise BadInput("%s: not JSON: %s (line %d, column %d)"
                       % (path, exc.msg, exc.lineno, exc.colno)) from None
    except ValueError as exc:
        raise BadInput("%s: not JSON: %s" % (path, exc)) from None
    except RecursionError:
        raise BadInput("%s: not usable JSON: nested too deeply" % path) from None
    return parse_scan(doc, str(path))


def _parse_int(digits):
    # An integer too long for any field is kept as its (infinite) float: refused as not finite.
    return int(digits) if len(digits) <= 32 else float(digits)


def _reject_constant(name):
    raise ValueError("%s is not a number JSON allows" % name)


# --- writing --------------------------------------------------------------------------------------


def _round(v):
    # Files are for people too: 4 decimals is below every quantity's resolution (0.01° wire).
    return round(float(v), 4)


def scan_to_doc(scan):
    """The JSON document of a scan (what ``save_scan`` writes)."""
    doc = {"format": FORMAT}
    if scan.intensity is not None:
        doc["intensity"] = {"step_deg": scan.intensity_step_deg,
                            "samples": [int(v) for v in scan.intensity]}
    if scan.ranges_mm is not None:
        doc["range"] = {"step_deg": scan.range_step_deg, "max_mm": int(scan.max_mm),
                        "samples_mm": [int(v) for v in scan.ranges_mm]}
    if scan.features is not None:
        doc["features"] = [f.to_dict() for f in scan.features]
    doc["meta"] = dict(scan.meta or {})
    return doc


def check_output(path, what="output file"):
    """The file to write for ``path``, checked before any work is spent on it: a symbolic link is
    written through (its target replaced, the link kept); a directory, FIFO, device or socket is
    refused, as are an empty name, a read-only file and a directory that cannot take a new file.
    → the real path."""
    if not str(path):
        raise BadInput("%s '': an empty file name; give the file to write, e.g. %s here.json"
                       % (what, what))
    real = os.path.realpath(path)
    try:
        st = os.stat(real)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise BadInput("%s %s: %s" % (what, path, exc.strerror or exc)) from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise BadInput("%s %s: is a directory" % (what, path))
        if not stat.S_ISREG(st.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode)
                    else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                    else "not a regular file")
            raise BadInput("%s %s: is %s; give a regular file" % (what, path, kind))
        if not os.access(real, os.W_OK):
            raise BadInput("%s %s: the file is read-only" % (what, path))
    parent = os.path.dirname(real) or "."
    if not os.path.isdir(parent):
        raise BadInput("%s %s: directory %s does not exist" % (what, path, parent))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BadInput("%s %s: directory %s is not writable" % (what, path, parent))
    return real


def save_scan(path, scan, what="output file"):
    """Write ``scan`` as an ``omniscan/1`` file (atomically: a temporary file beside the real
    target, then rename; a symbolic link is written through). A medium that refuses the bytes
    (disk full, read-only filesystem) is ``OutputError`` (exit 4); a path that cannot be used,
    ``BadInput``."""
    real = check_output(path, what)
    doc = scan_to_doc(scan)
    tmp = "%s.tmp%d" % (real, os.getpid())
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, separators=(",", ":"))
            fh.write("\n")
        os.replace(tmp, real)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        exc.filename = str(path)
        raise error_for_os_error(exc, "cannot write %s" % what) from None

"""Board-side constants: firmware version, scan geometry and cadence, fault limits.

One place for every number the scan sequencer and the link service use. The names in ``SETTINGS``
are the board's settings: a board's wiring module may override any of them with ``FW_CONFIG`` (a
dict of those names). ``resolve(FW_CONFIG)`` runs once at boot (``main.settings``) and gives the one
object the scanner and the service read them from (the version and the angle unit included);
nothing reads a setting from this module directly, so the board unloads it once resolved.
Edge-detection defaults are the edge module's own (imported, not redefined here).
"""

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731 - CPython stand-in

FW_MAJOR = const(0)
FW_MINOR = const(1)
FW_PATCH = const(0)

# Sample angle unit of the wire and of SCAN's parameters: 0.1 degree; one revolution = 3600.
DDEG_PER_REV = const(3600)
# Sonar every 1 degree by default; finer than 0.5 degree is refused (the range buffer is sized for
# it, and 720 pings already take 42 s at 10 m).
SONAR_STEP_DDEG = const(10)
SONAR_MIN_STEP_DDEG = const(5)
SONAR_MAX_MM = const(10000)
# Air temperature at the scanner in degC (board.json sonar.air_temp_c): the speed of sound follows
# from it (sound_mm_per_s), for the sonar's conversion of echo time to range and for the
# time-of-flight limit. At 20 degC, 343 m/s: a round trip to 10 m takes 58309 us.
AIR_TEMP_C = const(20)
AIR_TEMP_RANGE_C = (-40, 60)


def sound_mm_per_s(temp_c):
    """The speed of sound in air at ``temp_c`` degC, mm/s, in integers: 343.0 m/s at 20 degC and
    0.6 m/s per degC (within 0.1 % of 331.3 m/s x sqrt(1 + T / 273.15) from -20 to 40 degC)."""
    return 343000 + 600 * (temp_c - 20)

# A PROGRESS packet at most every this many 0.1 degree, whatever the host asks (bounds the traffic
# while turning: 360 frames of 18 bytes per revolution at most: 5 header + 7 payload + 4 CRC, one
# COBS code byte and the delimiter, as protocol/vectors/board.json's PROGRESS vector shows).
PROGRESS_MIN_DDEG = const(10)
# Finding the index mark: give up after this many revolutions' worth of steps.
INDEX_SEARCH_REVS = const(2)
# The index must come back within this many sample steps of a full revolution; beyond it the scan
# is refused (ERROR LOST_STEPS). Within it the count is reported in SCAN_END.lost_steps.
LOST_STEPS_TOLERANCE = const(1)
# The index is looked for this many sample steps past a full revolution before INDEX_NOT_FOUND.
LOST_STEPS_WINDOW = const(36)
# the edge module's own defaults (firmware/edges.py)
from edges import DEFAULT_THRESHOLD_Q8 as EDGE_THRESHOLD_Q8  # noqa: F401 (for config's readers)
from edges import DEFAULT_HALF_WIDTH as LOWPASS_HALF_WIDTH  # noqa: F401
# features the board keeps per scan (for RESEND); beyond it the detector keeps the strongest
from edges import DEFAULT_MAX_FEATURES as MAX_FEATURES  # noqa: F401
# The edge detector's viper fast path (False: the bytecode reference; same results).
EDGE_VIPER = True

# Fixed by the build, not settings: the resolved object carries them too, so that the scanner and
# the service hold no reference to this module (main.settings unloads it once resolved).
_FIXED = ("FW_MAJOR", "FW_MINOR", "FW_PATCH", "DDEG_PER_REV")
# Every setting a board may override (FW_CONFIG); the version and the wire's angle unit are not.
SETTINGS = ("SONAR_STEP_DDEG", "SONAR_MIN_STEP_DDEG", "SONAR_MAX_MM", "AIR_TEMP_C",
            "PROGRESS_MIN_DDEG", "INDEX_SEARCH_REVS", "LOST_STEPS_TOLERANCE", "LOST_STEPS_WINDOW",
            "EDGE_THRESHOLD_Q8", "LOWPASS_HALF_WIDTH", "MAX_FEATURES", "EDGE_VIPER")


class Settings:
    """The settings in force on this board: one attribute per name in SETTINGS, the fixed values
    (firmware version, DDEG_PER_REV) and what follows from them (SOUND_MM_PER_S)."""


def resolve(overrides=None):
    """The defaults above with a wiring module's FW_CONFIG applied (an unknown name or a value that
    is not an int — a bool for EDGE_VIPER — is refused: a typo must not pass)."""
    s = Settings()
    g = globals()
    for name in _FIXED + SETTINGS:
        setattr(s, name, g[name])
    if overrides:
        for name in overrides:
            if name not in SETTINGS:
                raise ValueError("FW_CONFIG: unknown setting %s" % name)
            v = overrides[name]
            if not isinstance(v, (int, bool)):
                raise ValueError("FW_CONFIG: %s = %r is not an integer" % (name, v))
            setattr(s, name, v)
    lo, hi = AIR_TEMP_RANGE_C
    if not lo <= s.AIR_TEMP_C <= hi:
        raise ValueError("FW_CONFIG: AIR_TEMP_C = %r is not in %d..%d degC" % (s.AIR_TEMP_C, lo, hi))
    s.SOUND_MM_PER_S = sound_mm_per_s(s.AIR_TEMP_C)
    return s

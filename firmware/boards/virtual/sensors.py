"""Virtual turntable, line sensor, sonar, clock and pose for the virtual board (docs/ARCHITECTURE.md).

A ``Rig`` owns the clean profiles of the current pose (rendered from a ``world.World`` when the pose
is set: the physics of a scan is precomputed, never per step) and hands out the objects the board's
wiring module (``boards/virtual/hw.py``) exports: ``rig.turntable``, ``rig.line``, ``rig.sonar``,
``rig.clock``, ``rig.pose``. Per-step calls (``advance``, ``at_index``, ``read``, ``ping_mm``,
``ticks_us``...) do integer work only and allocate nothing.

Noise is drawn from one seeded xorshift32 stream per rig, in call order: a fresh rig with the same
arguments gives the same first scan bit for bit; later scans draw fresh noise. Illumination (gain
and offset of the line sensor) drifts once per revolution, when the turntable passes the index.

``ReplayRig`` serves a recorded scan's raw samples instead (``--replay``), resampled to the board's
steps when the recording's step differs.
"""

from array import array

try:
    from micropython import const
except ImportError:
    def const(x):
        return x

# world.py (ray casting, JSON) is imported only while a pose is rendered and may be dropped again
# afterwards (``unload_world``): on a small heap the board keeps only the rendered profiles.
#: The virtual sonar's maximum range, mm (the ray caster's too: world.py takes it from here).
SONAR_MAX_MM = const(10000)
_SONAR_RAYS_PER_DEG = const(2)   # world.SONAR_RAYS_PER_DEG


def xorshift32(x):
    """Next state of Marsaglia's xorshift32 (13, 17, 5); x is a non-zero 32-bit state."""
    x ^= (x << 13) & 0xFFFFFFFF
    x ^= x >> 17
    x ^= (x << 5) & 0xFFFFFFFF
    return x & 0xFFFFFFFF


class Noise:
    """The virtual board's seeded xorshift32 stream, integers only (so a draw allocates nothing):
    the sensors' noise, and the host's generated rooms (``evaluation/worlds.py``)."""

    def __init__(self, seed):
        s = (int(seed) & 0xFFFFFFFF) * 2654435761 + 0x9E3779B9
        self.state = (s & 0xFFFFFFFF) or 0x6D2B79F5
        for _ in range(4):
            self.next()

    def next(self):
        self.state = xorshift32(self.state)
        return self.state

    def gauss_x1000(self):
        """Approximately normal, in 1/1000 sigma: Irwin-Hall sum of 4 x 12 bits, centred and scaled
        (mean 4 * 2047.5 = 8190, sd sqrt(4 * 4096**2 / 12) = 2364.9)."""
        s = 0
        for _ in range(4):
            self.state = xorshift32(self.state)
            s += self.state >> 20
        return ((s - 8190) * 1000) // 2365

# --- the simulated hardware (defaults; hw.py may pass others) ---------------------------------------
SAMPLES_PER_REV = const(3600)          # 0.1 degree per sample step
#: 200 full steps x 16 microsteps x 4.5:1 belt = 14400 microsteps, 4 per 0.1 degree sample
MOTOR_STEPS_PER_REV = const(14400)
#: One sample step (0.1 degree) every 0.5 ms. The sonar's ping blocks for the echo's flight (up to
#: 58.3 ms at 10 m) and pings start at most every cycle_us (60.3 ms), so the ten steps of one degree
#: (5 ms) fit beside the longest echo: 5 + 58.3 < 64.1 ms = 1.1 x the flight time, and the scan is
#: paced by the sonar's time of flight (1.034 x), not by the motor. A 5 ms step would need
#: 50 ms + echo per degree: 1.15 x or more.
STEP_PERIOD_US = const(500)
#: Speed of sound 343 m/s: an echo from r mm returns after 2 r / 0.343 us = r * 5831 / 1000 us.
TOF_US_PER_M = const(5831)
#: Transducer ring-down and settling between pings (HC-SR04 class: >= 60 ms cycle at 10 m).
SONAR_SETTLE_US = const(2000)
#: Line sensor: ADC noise 2.0 counts rms (a 12-bit SAR with a TSL1401 at mid-scale).
LINE_NOISE_X100 = const(200)
#: Illumination drift between scans: gain within +-8 %, offset within +-40 counts.
GAIN_DRIFT_PERMILLE = const(80)
OFFSET_DRIFT_COUNTS = const(40)
#: RP2040 ADC erratum E11: readings within this many codes of 512/1536/2560/3584 come out as that code.
ADC_SPIKE_BAND = const(2)
#: Sonar range noise: 3 mm + 0.5 % of the range, rms.
SONAR_NOISE_MM = const(3)
SONAR_NOISE_PERMILLE = const(5)
_TICKS_PERIOD = const(1 << 30)          # MicroPython's ticks wrap at 2**30
_TICKS_MASK = const((1 << 30) - 1)
_TICKS_HALF = const(1 << 29)


class SimClock:
    """Simulated microseconds: advanced by the physics (steps, pings, sleeps), never by waiting,
    unless ``realtime`` (then each advance also sleeps for real)."""

    def __init__(self, start_us=0, realtime=False):
        self.now_us = start_us
        self.realtime = realtime
        if realtime:
            import time
            self._sleep_us = time.sleep_us if hasattr(time, "sleep_us") else \
                (lambda us: time.sleep(us / 1e6))

    def advance(self, us):
        if us > 0:
            self.now_us += us
            if self.realtime:
                self._sleep_us(us)

    def ticks_us(self):
        return self.now_us & _TICKS_MASK

    def ticks_diff(self, a, b):
        return ((a - b + _TICKS_HALF) & _TICKS_MASK) - _TICKS_HALF

    def sleep_us(self, n):
        self.advance(n)


class Turntable:
    """Steps one sample (0.1 degree) per ``advance``; the index mark is at sample 0."""

    def __init__(self, rig, samples_per_rev, motor_steps_per_rev, step_period_us):
        self._rig = rig
        self.samples_per_rev = samples_per_rev
        self.motor_steps_per_rev = motor_steps_per_rev
        self.step_period_us = step_period_us
        self.position = 0            # the true sample position (the firmware counts its own)
        self.lose_every = 0          # fault injection: every Nth advance does not move (0 = never)
        self.index_present = True    # fault injection: False = the index sensor never fires
        self._advances = 0

    def advance(self):
        self._rig.clock.advance(self.step_period_us)
        self._advances += 1
        if self.lose_every and self._advances % self.lose_every == 0:
            return
        p = self.position + 1
        if p >= self.samples_per_rev:
            p = 0
            self._rig._new_revolution()
        self.position = p

    def at_index(self):
        return self.index_present and self.position == 0


class LineSensor:
    """12-bit counts: clean profile x illumination gain + offset + ADC noise, with the E11 codes."""

    def __init__(self, rig):
        self._rig = rig

    def read(self):
        rig = self._rig
        v = (rig.line_clean[rig.turntable.position] * rig.gain_q12 + 2048) >> 12
        v += rig.offset_counts + (rig.prng.gauss_x1000() * LINE_NOISE_X100 + 50000) // 100000
        if v < 0:
            v = 0
        elif v > 4095:
            v = 4095
        code = (v & ~0x3FF) | 0x200   # the nearest of 512, 1536, 2560, 3584
        if -ADC_SPIKE_BAND <= v - code <= ADC_SPIKE_BAND:
            v = code
        return v


class Sonar:
    """Wide-beam sonar: the nearest echo in its cone at the turntable's angle, 0 = no echo."""

    def __init__(self, rig):
        self._rig = rig
        self.dead = False   # fault injection: the sensor never answers
        self._last_mm = 0

    def cycle_us(self, max_mm):
        return (max_mm * TOF_US_PER_M) // 1000 + SONAR_SETTLE_US

    def _clean(self):
        """The noise-free echo range (mm) of the profile sample nearest the turntable's angle."""
        rig = self._rig
        n = len(rig.sonar_clean)
        spr = rig.turntable.samples_per_rev
        k = (rig.turntable.position * n * 2 + spr) // (2 * spr)
        if k >= n:
            k -= n
        return rig.sonar_clean[k]

    def _echo(self, r, max_mm):
        """The ping's time of flight on the clock; r in mm, or 0 when no echo comes back."""
        if r <= 0 or r > max_mm:
            self._rig.clock.advance((max_mm * TOF_US_PER_M) // 1000)
            return 0
        self._rig.clock.advance((r * TOF_US_PER_M) // 1000)
        return r

    def fire(self, max_mm):
        """Ping now (the flight time passes here); ``echo_mm()`` gives its range."""
        self._last_mm = self.ping_mm(max_mm)

    def echo_mm(self):
        return self._last_mm

    def ping_mm(self, max_mm):
        rig = self._rig
        if self.dead:
            rig.clock.advance(self.cycle_us(max_mm))
            return -1
        r = self._clean()
        if r:
            r += (rig.prng.gauss_x1000() * (SONAR_NOISE_MM * 1000 + r * SONAR_NOISE_PERMILLE)) // 1000000
        return self._echo(r, max_mm)


class Pose:
    """The virtual robot's pose: position (mm) and heading (1/100 degree: the world bearing of the
    scanner's index mark, counter-clockwise from +x). Setting it checks the robot's footprint
    against the world (``world.World.free`` / ``move``) and re-renders the rig's clean profiles
    (on a lazy rig, in slices: ``Rig.work``)."""

    def __init__(self, rig):
        self._rig = rig

    def get(self):
        rig = self._rig
        return (rig.x_mm, rig.y_mm, rig.heading_cdeg)

    def set(self, x_mm, y_mm, heading_cdeg=0, move=False):
        """Place the robot at (x_mm, y_mm), or with ``move`` drive it there straight from where it
        is, facing ``heading_cdeg``. Returns True when blocked: a place inside an obstacle or
        outside the room is refused (the pose stays as it was); a move stops where the robot
        first touches a wall or box (the bump), and the robot is rendered there. A replayed scan
        has no world: every pose is accepted."""
        rig = self._rig
        blocked = False
        w = rig.world
        if w is not None:
            if isinstance(w, str):
                from . import world as world_module
                w = world_module.World.load(w)
            if move:
                x_mm, y_mm, blocked = w.move(rig.x_mm, rig.y_mm, x_mm, y_mm)
            elif not w.free(x_mm, y_mm):
                return True
        rig.set_pose(x_mm, y_mm, heading_cdeg, w)
        return blocked


class Rig:
    """The simulated sensors looking into ``world`` (a ``world.World``) from ``pose_mm``, the
    scanner's index mark facing the world bearing ``heading_cdeg`` (hundredths of a degree, ccw from
    +x, an int: the heading is applied once per render, never per step)."""

    def __init__(self, world, pose_mm=None, seed=1, samples_per_rev=SAMPLES_PER_REV,
                 motor_steps_per_rev=MOTOR_STEPS_PER_REV, step_period_us=STEP_PERIOD_US,
                 realtime=False, start_us=0, unload_world=False, heading_cdeg=0, lazy=False):
        if samples_per_rev < 360 or samples_per_rev > 36000:
            raise ValueError("invalid samples per revolution: %d" % samples_per_rev)
        # world: a world.World, or the path of a world file, loaded for each render; with
        # unload_world the module and the world are dropped after rendering (board use)
        self.world = world
        self.unload_world = unload_world
        # lazy: a pose change only starts the render (``work()`` does it in slices, so the board
        # answers the host meanwhile); the first render, at construction, is always done at once
        self.lazy = lazy
        self._job = None  # the render under way: a world.render_steps generator, or None
        self.prng = Noise(seed)
        self.clock = SimClock(start_us, realtime)
        self.turntable = Turntable(self, samples_per_rev, motor_steps_per_rev, step_period_us)
        self.line = LineSensor(self)
        self.sonar = Sonar(self)
        self.pose = Pose(self)
        self.line_clean = array("H", bytes(2 * samples_per_rev))
        self.sonar_clean = array("H", bytes(2 * 360 * _SONAR_RAYS_PER_DEG))
        self.gain_q12 = 4096
        self.offset_counts = 0
        self.x_mm = 0
        self.y_mm = 0
        self.heading_cdeg = int(heading_cdeg) % 36000
        self.places = {}
        self._new_revolution()
        if world is not None:
            self._render(pose_mm, True)

    def set_pose(self, x_mm, y_mm, heading_cdeg=None, world=None):
        """Move the robot to (x_mm, y_mm); ``heading_cdeg`` (hundredths of a degree) turns it too,
        None keeps the heading it has. ``world``: the world already loaded (else it is loaded).
        A lazy rig (the board's) only starts the render: ``work()`` does it in slices."""
        if heading_cdeg is not None:
            self.heading_cdeg = int(heading_cdeg) % 36000
        self._render((x_mm, y_mm), False, world)

    def _render(self, pose_mm, first, w=None):
        if w is None:
            w = self.world
            if isinstance(w, str):
                from . import world as world_module
                w = world_module.World.load(w)
                world_module = None
        if first:
            self.places = w.places
            if pose_mm is None:
                pose_mm = w.places.get("target", (0, 0))
        # rendered at the exact pose (generated scenes use 0.1 mm); reported in whole mm, at once
        x = float(pose_mm[0])
        y = float(pose_mm[1])
        self.x_mm = int(round(x))
        self.y_mm = int(round(y))
        # a render under way for an earlier pose is dropped: this one overwrites the profiles
        self._job = w.render_steps(x, y, self.line_clean, self.sonar_clean,
                                   self.heading_cdeg * 0.00017453292519943295)
        w = None
        if first or not self.lazy:
            self.finish()

    def work(self):
        """One slice of the render under way (``world.RENDER_CHUNK`` samples); True while more
        remains, False when the profiles are whole. The board's service loop calls it between
        the host's bytes, and finishes it before a scan reads the profiles."""
        job = self._job
        if job is None:
            return False
        try:
            next(job)
            return True
        except StopIteration:
            pass
        job = None
        self._job = None
        if isinstance(self.world, str) and self.unload_world:
            _forget("world")
        return False

    def finish(self):
        """Complete the render under way (if any): the profiles are then those of the pose."""
        while self.work():
            pass

    def _new_revolution(self):
        # illumination of the next revolution: integers from the noise stream, no allocation
        span = 2 * GAIN_DRIFT_PERMILLE + 1
        self.gain_q12 = 4096 + ((self.prng.next() >> 8) % span - GAIN_DRIFT_PERMILLE) * 4096 // 1000
        span = 2 * OFFSET_DRIFT_COUNTS + 1
        self.offset_counts = (self.prng.next() >> 8) % span - OFFSET_DRIFT_COUNTS


class ReplayRig(Rig):
    """Serves a recorded scan's raw samples (no noise): ``intensity`` / ``ranges_mm`` sequences with
    their steps, resampled to ``samples_per_rev`` (linear for intensity, nearest for range)."""

    def __init__(self, intensity, intensity_step_ddeg, ranges_mm, range_step_ddeg,
                 samples_per_rev=SAMPLES_PER_REV, **kw):
        n_i = len(intensity)
        n_r = len(ranges_mm)
        if n_i < 1 or n_i * intensity_step_ddeg != 3600:
            raise ValueError("replay: %d intensity samples at %d ddeg is not one revolution"
                             % (n_i, intensity_step_ddeg))
        if n_r < 1 or n_r * range_step_ddeg != 3600:
            raise ValueError("replay: %d range samples at %d ddeg is not one revolution"
                             % (n_r, range_step_ddeg))
        Rig.__init__(self, None, None, samples_per_rev=samples_per_rev, **kw)
        spr = samples_per_rev
        out = self.line_clean
        # a recording from a sensor with more than 12 bits is shifted into 12 (as edges.extract
        # does on the host: edges.counts_shift), so board and host see the same counts
        top = 0
        for v in intensity:
            if v > top:
                top = v
        shift = 0
        while (top >> shift) > 4095:
            shift += 1
        for i in range(spr):
            # position in the recording, in 1/1024 of its samples
            pos = (i * n_i * 1024) // spr
            k = pos >> 10
            f = pos & 1023
            a = intensity[k % n_i]
            b = intensity[(k + 1) % n_i]
            out[i] = ((a >> shift) * (1024 - f) + (b >> shift) * f + 512) >> 10
        self.sonar_clean = array("H", bytes(2 * n_r))
        for k in range(n_r):
            self.sonar_clean[k] = ranges_mm[k]
        self.gain_q12 = 4096
        self.offset_counts = 0

    def set_pose(self, x_mm, y_mm, heading_cdeg=None, world=None):
        self.x_mm = int(x_mm)
        self.y_mm = int(y_mm)
        if heading_cdeg is not None:
            self.heading_cdeg = int(heading_cdeg) % 36000

    def _new_revolution(self):
        self.gain_q12 = 4096
        self.offset_counts = 0


class _ReplayLine(LineSensor):
    def read(self):
        rig = self._rig
        return rig.line_clean[rig.turntable.position]


class _ReplaySonar(Sonar):
    def ping_mm(self, max_mm):
        return self._echo(self._clean(), max_mm)  # the recording already has its noise


def _replay_objects(rig):
    rig.line = _ReplayLine(rig)
    rig.sonar = _ReplaySonar(rig)
    return rig


def replay_rig(intensity, intensity_step_ddeg, ranges_mm, range_step_ddeg, **kw):
    """A ``ReplayRig`` whose line and sonar return the recording's samples exactly."""
    return _replay_objects(ReplayRig(intensity, intensity_step_ddeg, ranges_mm, range_step_ddeg, **kw))


def load_replay_bin(path, **kw):
    """A replay rig from the launcher's compact image (host/omnihoming/rig/virtual.py ``_replay_image``):
    ``<4sHHHH`` = b"OMRP", intensity count, range count, intensity step ddeg, range step ddeg, then
    the two little-endian u16 arrays. Read straight into arrays (a 32 KB heap cannot hold JSON)."""
    import struct
    with open(path, "rb") as f:
        head = f.read(12)
        if len(head) != 12 or head[:4] != b"OMRP":
            raise ValueError("replay: %s is not a replay image" % path)
        n_i, n_r, step_i, step_r = struct.unpack("<HHHH", head[4:])
        intensity = array("H", bytes(2 * n_i))
        ranges = array("H", bytes(2 * n_r))
        if f.readinto(intensity) != 2 * n_i or f.readinto(ranges) != 2 * n_r:
            raise ValueError("replay: %s is truncated" % path)
    if struct.pack("<H", 1) != b"\x01\x00":   # the image is little-endian; arrays are native
        intensity.byteswap()
        ranges.byteswap()
    return replay_rig(intensity, step_i, ranges, step_r, **kw)


def _forget(name):
    """Drop boards.virtual.<name> from the module table so the GC can free its code."""
    import sys
    import gc
    full = __name__.rsplit(".", 1)[0] + "." + name
    if full in sys.modules:
        del sys.modules[full]
    pkg = sys.modules.get(__name__.rsplit(".", 1)[0])
    if pkg is not None and hasattr(pkg, name):
        try:
            delattr(pkg, name)
        except (AttributeError, TypeError):
            pass
    gc.collect()


def load_replay_json(path, **kw):
    """A replay rig from an ``omniscan/1`` file's raw profiles (needs a heap that holds the parsed
    JSON: the host, tests, or a large unix-port heap; the launcher's binary image needs none)."""
    import json
    try:
        with open(path) as f:
            d = json.load(f)
        inten = d["intensity"]
        rng = d["range"]
        step_i = int(inten["step_deg"] * 10 + 0.5)
        step_r = int(rng["step_deg"] * 10 + 0.5)
        samples = inten["samples"]
        ranges = rng["samples_mm"]
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError("replay: %s has no raw intensity and range profiles" % path)
    return replay_rig(samples, step_i, ranges, step_r, **kw)


def make_rig(world_path=None, pose_mm=None, seed=1, realtime=False, replay=None, **kw):
    """The rig the virtual board's wiring module constructs (from its ``virtual_rig.json``).

    The world file is loaded for each render and then dropped (``unload_world``), so between
    renders the board holds only the profiles (about 9 KB), not the ray caster. ``lazy``: see
    ``Rig``.
    """
    if replay:
        return load_replay_bin(replay, seed=seed, realtime=realtime, **kw)
    # only on the board: on the host other modules hold world.py and must keep seeing one copy
    import sys
    kw.setdefault("unload_world", sys.implementation.name == "micropython")
    return Rig(str(world_path), pose_mm, seed=seed, realtime=realtime, **kw)


def simulate_scan(rig, sonar_step_samples=10, max_mm=SONAR_MAX_MM):
    """One revolution read the way a scanner reads it, from the index: (intensity, ranges) arrays.

    For the host (scene pairs) and for tests; the board's own sequencer lives in firmware/scanner.py.
    """
    rig.finish()
    tt = rig.turntable
    spr = tt.samples_per_rev
    while not tt.at_index():
        tt.advance()
    intensity = array("H", bytes(2 * spr))
    ranges = array("H", bytes(2 * (spr // sonar_step_samples)))
    for i in range(spr):
        intensity[i] = rig.line.read()
        if i % sonar_step_samples == 0:
            r = rig.sonar.ping_mm(max_mm)
            ranges[i // sonar_step_samples] = r if r > 0 else 0
        tt.advance()
    return intensity, ranges

"""A 2-D room for the virtual board: textured walls and boxes, ray casting, line-sensor and sonar physics.

Runs under the MicroPython unix port (inside the virtual board, with a heap as small as 32 KB) and
under CPython (the host generates scenes with it). Floats are used only when a pose's profiles are
rendered (once per pose, never per turntable step); geometry lives in ``array('f')``, profiles in
``array('H')``, so a world of a few dozen segments costs a few KB.

World file (JSON, ``"format": "omniworld/1"``)::

    {"format": "omniworld/1", "name": "...",
     "walls": [{"from": [x, y], "to": [x, y], "albedo": 0.5,
                "panels": [[length_mm, albedo], ...]}, ...],
     "boxes": [{"center": [x, y], "size": [w, d], "angle_deg": 0, "albedo": 0.6,
                "faces": [PANELS, PANELS, PANELS, PANELS]}, ...],
     "places": {"target": [x, y], "current": [x, y]}}

Coordinates in mm. ``panels`` split a segment, from its ``from`` end, into pieces of the given
lengths and albedo (0..1); beyond the last piece ``albedo`` holds. A box is four segments; face k
runs counter-clockwise from corner k. Angles are counter-clockwise from +x (the turntable's index
direction, docs/METHOD.md "Units and conventions").
"""

import math
from array import array

try:
    from micropython import const
except ImportError:
    def const(x):
        return x

from .sensors import SONAR_MAX_MM  # noqa: E402  (the virtual sonar's range, defined once)

# --- physics constants (how they were chosen is beside each) ---------------------------------------
#: Dark level and span of the line sensor's 12-bit counts: albedo 0 -> ~150, albedo 1 under full
#: light -> ~3750, leaving headroom for the illumination drift below.
LINE_BLACK_COUNTS = const(150)
LINE_SPAN_COUNTS = const(3600)
#: Shading: a surface seen face-on is brighter than one seen obliquely (diffuse room light):
#: I = albedo * (SHADE_FLAT + (1 - SHADE_FLAT) * |cos incidence|).
SHADE_FLAT = 0.7
#: Sub-rays per line sample: the pixel integrates its angular footprint, so an edge inside a sample
#: gives an intermediate value (sub-sample edge location survives; 3 gives 0.033 degree steps).
LINE_SUBRAYS = const(3)
#: Optical blur: binomial kernel of 7 taps (sigma = 1.22 samples = 0.12 degree at 0.1 degree steps).
BLUR_KERNEL = (1, 6, 15, 20, 15, 6, 1)
BLUR_SHIFT = const(6)
#: Sonar: ~15 degree cone (HC-SR04 class), rays every 0.5 degree; a surface echoes only when hit
#: within SONAR_MAX_INCIDENCE_DEG of its normal (specular: grazing walls drop out), or within
#: SONAR_CORNER_MM of a segment end (corners and box edges scatter back).
SONAR_CONE_DEG = 15.0
SONAR_RAYS_PER_DEG = const(2)
SONAR_MAX_INCIDENCE_DEG = 50.0
SONAR_CORNER_MM = 40.0
#: The robot's footprint: a circle of this radius around the scanner's axis. A pose is free when the
#: circle lies inside the room and touches no wall or box; a move stops where the circle first
#: touches one (a bump). 100 mm: a small differential-drive base with the scanner at its centre.
ROBOT_RADIUS_MM = 100.0
#: A move is checked every MOVE_PROBE_MM along its path (well under the radius, so no wall can slip
#: between two probes), and the contact point is then refined by bisection to MOVE_REFINE_MM.
MOVE_PROBE_MM = 10.0
MOVE_REFINE_MM = 1.0
#: Line samples (or sonar rays) a render does between two yields of ``render_steps``: 60 samples
#: are 180 ray casts, ~1.5 ms on the unix port of an idle 2-core machine (a whole render ~0.1 s).
RENDER_CHUNK = const(60)
#: Size limit on worlds (segments), so a world file cannot exhaust the board's heap.
MAX_SEGMENTS = const(256)
MAX_PANELS = const(2048)

_TWO_PI = 2.0 * math.pi


class WorldError(ValueError):
    """A world description that cannot be used (the message names the field)."""


# --- the world ---------------------------------------------------------------------------------------

def _num(v, where):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise WorldError("%s: expected a number, got %r" % (where, v))
    v = float(v)
    if v != v or v in (float("inf"), float("-inf")):
        raise WorldError("%s: not finite" % where)
    return v


def _point(v, where):
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise WorldError("%s: expected [x_mm, y_mm]" % where)
    return _num(v[0], where + "[0]"), _num(v[1], where + "[1]")


def _albedo(v, where):
    a = _num(v, where)
    if a < 0.0 or a > 1.0:
        raise WorldError("%s: albedo %r outside 0..1" % (where, a))
    return a


class World:
    """Segments with piecewise albedo; ``render`` fills a pose's clean line and sonar profiles."""

    def __init__(self, name="world"):
        self.name = name
        self.ax = array("f")
        self.ay = array("f")
        self.bx = array("f")
        self.by = array("f")
        self.albedo = array("f")      # per segment, beyond its panels
        self.pan_first = array("H")   # per segment: index of its first panel, and count
        self.pan_count = array("H")
        self.pan_end = array("f")     # per panel: distance from the segment start where it ends
        self.pan_albedo = array("f")
        self.wall = bytearray()       # per segment: 1 for a wall of the room, 0 for a box face
        self.places = {}
        self.boxes = []               # (cx, cy, half_w, half_d, angle_rad) for free-space tests

    # -- building ----------------------------------------------------------------------------------
    def add_segment(self, a, b, albedo=0.5, panels=None, where="segment", wall=True):
        if len(self.ax) >= MAX_SEGMENTS:
            raise WorldError("%s: more than %d segments" % (where, MAX_SEGMENTS))
        if (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 < 1.0:
            raise WorldError("%s: zero-length segment" % where)
        self.wall.append(1 if wall else 0)
        self.ax.append(a[0])
        self.ay.append(a[1])
        self.bx.append(b[0])
        self.by.append(b[1])
        self.albedo.append(_albedo(albedo, where + ".albedo"))
        self.pan_first.append(len(self.pan_end))
        end = 0.0
        count = 0
        for k, piece in enumerate(panels or ()):
            if not isinstance(piece, (list, tuple)) or len(piece) != 2:
                raise WorldError("%s.panels[%d]: expected [length_mm, albedo]" % (where, k))
            length = _num(piece[0], "%s.panels[%d][0]" % (where, k))
            if length <= 0.0:
                raise WorldError("%s.panels[%d]: length must be > 0" % (where, k))
            if len(self.pan_end) >= MAX_PANELS:
                raise WorldError("%s: more than %d panels in the world" % (where, MAX_PANELS))
            end += length
            self.pan_end.append(end)
            self.pan_albedo.append(_albedo(piece[1], "%s.panels[%d][1]" % (where, k)))
            count += 1
        self.pan_count.append(count)

    def add_box(self, center, size, angle_deg=0.0, albedo=0.5, faces=None, where="box"):
        cx, cy = center
        hw, hd = size[0] / 2.0, size[1] / 2.0
        if hw <= 0 or hd <= 0:
            raise WorldError("%s.size: must be > 0" % where)
        t = math.radians(angle_deg)
        c, s = math.cos(t), math.sin(t)
        corners = []
        for dx, dy in ((-hw, -hd), (hw, -hd), (hw, hd), (-hw, hd)):
            corners.append((cx + c * dx - s * dy, cy + s * dx + c * dy))
        if faces is not None and (not isinstance(faces, (list, tuple)) or len(faces) != 4):
            raise WorldError("%s.faces: expected 4 panel lists" % where)
        for k in range(4):
            self.add_segment(corners[k], corners[(k + 1) % 4], albedo,
                             faces[k] if faces else None, "%s.faces[%d]" % (where, k), wall=False)
        self.boxes.append((cx, cy, hw, hd, t))

    @classmethod
    def from_dict(cls, d):
        if not isinstance(d, dict):
            raise WorldError("world: expected a JSON object")
        fmt = d.get("format", "omniworld/1")
        if fmt != "omniworld/1":
            raise WorldError("format: %r is not omniworld/1" % (fmt,))
        w = cls(str(d.get("name", "world")))
        walls = d.get("walls", [])
        boxes = d.get("boxes", [])
        if not isinstance(walls, list) or not isinstance(boxes, list):
            raise WorldError("walls/boxes: expected lists")
        for i, wall in enumerate(walls):
            where = "walls[%d]" % i
            if not isinstance(wall, dict):
                raise WorldError("%s: expected an object" % where)
            w.add_segment(_point(wall.get("from"), where + ".from"), _point(wall.get("to"), where + ".to"),
                          wall.get("albedo", 0.5), wall.get("panels"), where)
        for i, box in enumerate(boxes):
            where = "boxes[%d]" % i
            if not isinstance(box, dict):
                raise WorldError("%s: expected an object" % where)
            size = _point(box.get("size"), where + ".size")
            w.add_box(_point(box.get("center"), where + ".center"), size,
                      _num(box.get("angle_deg", 0.0), where + ".angle_deg"),
                      box.get("albedo", 0.5), box.get("faces"), where)
        if not len(w.ax):
            raise WorldError("world: no walls or boxes")
        places = d.get("places", {})
        if not isinstance(places, dict):
            raise WorldError("places: expected an object")
        for name in places:
            w.places[name] = _point(places[name], "places.%s" % name)
        return w

    @classmethod
    def load(cls, path):
        import json
        try:
            with open(path) as f:
                d = json.load(f)
        except OSError:
            raise WorldError("%s: cannot read the world file" % path)
        except ValueError:
            raise WorldError("%s: not valid JSON" % path)
        return cls.from_dict(d)

    # -- geometry ----------------------------------------------------------------------------------
    def _albedo_at(self, i, s_mm):
        first = self.pan_first[i]
        for k in range(first, first + self.pan_count[i]):
            if s_mm < self.pan_end[k]:
                return self.pan_albedo[k]
        return self.albedo[i]

    def cast(self, x, y, phi):
        """Nearest hit of the ray from (x, y) (mm) at angle phi (rad), or None: a tuple
        (t_mm distance, segment index, s_mm along the segment, |cos incidence|, segment length mm)."""
        ux = math.cos(phi)
        uy = math.sin(phi)
        return self._cast(x, y, ux, uy, range(len(self.ax)))

    def _cast(self, x, y, ux, uy, segs):
        best_t = 1e30
        best = -1
        best_s = 0.0
        ax, ay, bx, by = self.ax, self.ay, self.bx, self.by
        for i in segs:
            ex = bx[i] - ax[i]
            ey = by[i] - ay[i]
            den = ux * ey - uy * ex
            if -1e-9 < den < 1e-9:
                continue
            wx = ax[i] - x
            wy = ay[i] - y
            t = (wx * ey - wy * ex) / den
            if t <= 1.0 or t >= best_t:
                continue
            s = (wx * uy - wy * ux) / den
            if s < 0.0 or s > 1.0:
                continue
            best_t = t
            best = i
            best_s = s
        if best < 0:
            return None
        i = best
        ex = bx[i] - ax[i]
        ey = by[i] - ay[i]
        length = math.sqrt(ex * ex + ey * ey)
        cos_inc = (ux * ey - uy * ex) / length
        if cos_inc < 0:
            cos_inc = -cos_inc
        return best_t, i, best_s * length, cos_inc, length

    def _sectors(self, x, y, n_sectors):
        """For each of n_sectors equal angular sectors around (x, y), the segments that reach into it."""
        sectors = [[] for _ in range(n_sectors)]
        width = _TWO_PI / n_sectors
        for i in range(len(self.ax)):
            pa = math.atan2(self.ay[i] - y, self.ax[i] - x) % _TWO_PI
            pb = math.atan2(self.by[i] - y, self.bx[i] - x) % _TWO_PI
            span = (pb - pa) % _TWO_PI
            if span > math.pi:          # take the short way round: a segment subtends < 180 degrees
                pa, span = pb, _TWO_PI - span
            k0 = int(pa / width)
            k1 = int((pa + span) / width)
            for k in range(k0, k1 + 1):
                sectors[k % n_sectors].append(i)
        return sectors

    def render(self, x, y, line_out, sonar_out, heading_rad=0.0):
        """Clean (noise-free) profiles seen from (x, y): ``line_out`` (array('H'), one sample per step,
        counts before illumination drift and noise, blurred) and ``sonar_out`` (array('H'), nearest
        echo in the cone at SONAR_RAYS_PER_DEG directions per degree, 0 = none, mm).

        ``heading_rad`` is the world bearing of the scanner's index mark (ccw): sample k looks along
        the world bearing heading + k * step, so a scan at heading h is the heading-0 scan turned by -h.
        """
        for _ in self.render_steps(x, y, line_out, sonar_out, heading_rad):
            pass

    def render_steps(self, x, y, line_out, sonar_out, heading_rad=0.0, chunk=RENDER_CHUNK):
        """``render`` in slices: a generator that yields after every ``chunk`` line samples (and
        every ``chunk`` sonar rays), so that the board's service loop can answer the host between
        them (a pose change costs the board ~0.1 s of ray casting, seconds on a loaded host). The
        profiles are whole only when the generator is exhausted."""
        n = len(line_out)
        if heading_rad < 0.0 or heading_rad >= _TWO_PI:
            heading_rad = heading_rad % _TWO_PI
        sectors = self._sectors(x, y, 72)
        sector_w = 72.0 / _TWO_PI
        sub = LINE_SUBRAYS
        step = _TWO_PI / n
        span = LINE_SPAN_COUNTS / sub
        for k in range(n):
            acc = 0.0
            for j in range(sub):
                phi = heading_rad + (k + (j + 0.5) / sub - 0.5) * step
                if phi < 0:
                    phi += _TWO_PI
                hit = self._cast(x, y, math.cos(phi), math.sin(phi),
                                 sectors[int(phi * sector_w) % 72])
                if hit is not None:
                    t, i, s_mm, cos_inc, _ = hit
                    acc += self._albedo_at(i, s_mm) * (SHADE_FLAT + (1.0 - SHADE_FLAT) * cos_inc)
            line_out[k] = LINE_BLACK_COUNTS + int(acc * span + 0.5)
            if k % chunk == chunk - 1:
                yield k
        self._blur(line_out)
        yield n
        for _ in self._render_sonar(x, y, sonar_out, sectors, sector_w, heading_rad, chunk):
            yield n

    @staticmethod
    def _blur(buf):
        """Circular binomial blur in place, integers; only the kernel's overwritten inputs are kept."""
        n = len(buf)
        k0, k1, k2, k3 = BLUR_KERNEL[0], BLUR_KERNEL[1], BLUR_KERNEL[2], BLUR_KERNEL[3]
        head = (buf[0], buf[1], buf[2])                   # inputs 0..2, overwritten before the end
        m3, m2, m1 = buf[n - 3], buf[n - 2], buf[n - 1]   # inputs at i-3, i-2, i-1
        half = 1 << (BLUR_SHIFT - 1)
        for i in range(n):
            c = buf[i]
            p1 = buf[i + 1] if i + 1 < n else head[i + 1 - n]
            p2 = buf[i + 2] if i + 2 < n else head[i + 2 - n]
            p3 = buf[i + 3] if i + 3 < n else head[i + 3 - n]
            buf[i] = (k0 * (m3 + p3) + k1 * (m2 + p2) + k2 * (m1 + p1) + k3 * c + half) >> BLUR_SHIFT
            m3, m2, m1 = m2, m1, c

    def _render_sonar(self, x, y, out, sectors, sector_w, heading_rad=0.0, chunk=RENDER_CHUNK):
        """The sonar profile (see ``render``); a generator yielding every ``chunk`` rays."""
        m = len(out)
        step = _TWO_PI / m
        cos_max = math.cos(math.radians(SONAR_MAX_INCIDENCE_DEG))
        # echo range per ray direction (0 = no echo), reusing out as the per-ray buffer first
        for k in range(m):
            phi = heading_rad + k * step
            hit = self._cast(x, y, math.cos(phi), math.sin(phi), sectors[int(phi * sector_w) % 72])
            r = 0
            if hit is not None:
                t, i, s_mm, cos_inc, length = hit
                if t <= SONAR_MAX_MM and (cos_inc >= cos_max or s_mm < SONAR_CORNER_MM
                                          or length - s_mm < SONAR_CORNER_MM):
                    r = int(t + 0.5)
            out[k] = r
            if k % chunk == chunk - 1:
                yield k
        # nearest echo within the cone: a sliding minimum over +-half cone (ring of raw values)
        half = int(SONAR_CONE_DEG * m / 720.0 + 0.5)
        raw = array("H", out)   # once per pose: m <= 720 samples, 1.4 KB
        for k in range(m):
            best = 0
            for d in range(-half, half + 1):
                r = raw[(k + d) % m]
                if r and (best == 0 or r < best):
                    best = r
            out[k] = best
            if k % chunk == chunk - 1:
                yield k

    # -- free space (for generated scenes and pose checks) -------------------------------------------
    def clearance_mm(self, x, y):
        """Distance from (x, y) to the nearest segment, negative inside a box."""
        best = 1e30
        for i in range(len(self.ax)):
            ex = self.bx[i] - self.ax[i]
            ey = self.by[i] - self.ay[i]
            l2 = ex * ex + ey * ey
            t = ((x - self.ax[i]) * ex + (y - self.ay[i]) * ey) / l2
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            dx = self.ax[i] + t * ex - x
            dy = self.ay[i] + t * ey - y
            d = math.sqrt(dx * dx + dy * dy)
            if d < best:
                best = d
        for cx, cy, hw, hd, a in self.boxes:
            c, s = math.cos(a), math.sin(a)
            lx = c * (x - cx) + s * (y - cy)
            ly = -s * (x - cx) + c * (y - cy)
            if -hw < lx < hw and -hd < ly < hd:
                return -best
        return best

    def in_room(self, x, y):
        """True when (x, y) lies inside the room the walls enclose (even-odd rule over the wall
        segments, a ray towards +x). A world without walls has no room to leave: always True."""
        inside = False
        walls = 0
        ax, ay, bx, by = self.ax, self.ay, self.bx, self.by
        for i in range(len(ax)):
            if not self.wall[i]:
                continue
            walls += 1
            y1 = ay[i]
            y2 = by[i]
            if (y1 > y) != (y2 > y) and x < ax[i] + (y - y1) * (bx[i] - ax[i]) / (y2 - y1):
                inside = not inside
        return inside or walls == 0

    def free(self, x, y, radius_mm=ROBOT_RADIUS_MM):
        """True when the robot (a circle of ``radius_mm`` around (x, y)) fits: inside the room,
        outside every box, touching no segment."""
        return self.clearance_mm(x, y) >= radius_mm and self.in_room(x, y)

    def move(self, x0, y0, x1, y1, radius_mm=ROBOT_RADIUS_MM):
        """Drive the robot straight from (x0, y0) towards (x1, y1): ``(x, y, bumped)``, where it
        stops. ``bumped`` is True when it met a wall or box on the way (it stops at the contact,
        within MOVE_REFINE_MM); from a pose that is not free it does not move at all.
        Probes every MOVE_PROBE_MM (floats; once per move, never per turntable step)."""
        if not self.free(x0, y0, radius_mm):
            return x0, y0, True
        dx = x1 - x0
        dy = y1 - y0
        length = math.sqrt(dx * dx + dy * dy)
        n = int(length / MOVE_PROBE_MM) + 1
        good = 0.0                       # fraction of the path known free
        for k in range(1, n + 1):
            f = k / n
            if not self.free(x0 + f * dx, y0 + f * dy, radius_mm):
                bad = f
                while (bad - good) * length > MOVE_REFINE_MM:
                    mid = 0.5 * (good + bad)
                    if self.free(x0 + mid * dx, y0 + mid * dy, radius_mm):
                        good = mid
                    else:
                        bad = mid
                return x0 + good * dx, y0 + good * dy, True
            good = f
        return x1, y1, False

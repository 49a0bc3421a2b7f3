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
     "people": [{"at": [x, y], "radius": 220, "albedo": 0.35, "echo_deg": 30,
                 "walk_to": [x, y]}, ...],
     "light": {"gain": 1.0,
               "sides": [{"through": [x, y], "toward_deg": 0, "gain": 1.25, "soft_mm": 1000}, ...],
               "lamps": [{"at": [x, y], "gain": 0.6, "reach_mm": 1500}, ...]},
     "places": {"target": [x, y], "current": [x, y]}}

Coordinates in mm. ``panels`` split a segment, from its ``from`` end, into pieces of the given
lengths and albedo (0..1); beyond the last piece ``albedo`` holds. A box is four segments; face k
runs counter-clockwise from corner k. Angles are counter-clockwise from +x (the turntable's index
direction, docs/METHOD.md "Units and conventions").

``people`` (optional) are upright cylinders of ``radius`` (a body seen from the scanner's height):
their own ``albedo`` (clothing), and their own sonar echo — a soft body returns the ping only where
it is hit within ``echo_deg`` of its surface normal (default 30), elsewhere it swallows it (no echo
from that direction, and it still hides what is behind it). A person with ``walk_to`` walks
there from ``at`` during the revolution, at an even pace from the index mark on: the sample at
angle θ (in the scanner's frame, from the index) sees the person at fraction θ / 360° of the way.
People block the robot like boxes (``clearance_mm``: the whole path of a walker).

``light`` (optional) scales what the line sensor sees of every surface point p (the albedo, before
shading): ``gain`` × Π over ``sides`` of (1 + (side gain − 1) × ramp) + Σ over ``lamps`` of
lamp gain × reach² / (reach² + |p − lamp|²). A side's ramp rises linearly from 0 to 1 across
``soft_mm`` centred on the line through ``through`` across the direction ``toward_deg``: a room
lit more (gain > 1) or less (< 1) from that side. A lamp switched on brightens the surfaces near it
(its gain at its own place, a quarter of it at 1.7 reach away). No light entry: gain 1 everywhere.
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
MAX_PEOPLE = const(16)
MAX_LIGHTS = const(8)
#: A person's sonar echo by default: returned within this angle of the body's surface normal.
PERSON_ECHO_DEG = 30.0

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
        # people: centre at the index mark, walk over one revolution, radius, albedo, cos echo angle
        self.p_x = array("f")
        self.p_y = array("f")
        self.p_dx = array("f")
        self.p_dy = array("f")
        self.p_r = array("f")
        self.p_albedo = array("f")
        self.p_echo_cos = array("f")
        # light: overall gain, sides (unit direction, offset of the ramp's centre, width, gain),
        # lamps (place, reach squared, gain); lit is False while all of it is the identity
        self.light_gain = 1.0
        self.s_ux = array("f")
        self.s_uy = array("f")
        self.s_c = array("f")
        self.s_soft = array("f")
        self.s_gain = array("f")
        self.m_x = array("f")
        self.m_y = array("f")
        self.m_reach2 = array("f")
        self.m_gain = array("f")
        self.lit = False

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

    def add_person(self, at, radius_mm=220.0, albedo=0.35, echo_deg=PERSON_ECHO_DEG, walk_to=None,
                   where="person"):
        if len(self.p_x) >= MAX_PEOPLE:
            raise WorldError("%s: more than %d people" % (where, MAX_PEOPLE))
        if radius_mm <= 0.0 or radius_mm > 2000.0:
            raise WorldError("%s.radius: %r outside (0, 2000] mm" % (where, radius_mm))
        if echo_deg < 0.0 or echo_deg > 90.0:
            raise WorldError("%s.echo_deg: %r outside 0..90" % (where, echo_deg))
        self.p_x.append(at[0])
        self.p_y.append(at[1])
        self.p_dx.append(0.0 if walk_to is None else walk_to[0] - at[0])
        self.p_dy.append(0.0 if walk_to is None else walk_to[1] - at[1])
        self.p_r.append(radius_mm)
        self.p_albedo.append(_albedo(albedo, where + ".albedo"))
        self.p_echo_cos.append(math.cos(math.radians(echo_deg)))

    def add_side_light(self, through, toward_deg, gain, soft_mm=1000.0, where="light.sides"):
        if len(self.s_gain) >= MAX_LIGHTS:
            raise WorldError("%s: more than %d" % (where, MAX_LIGHTS))
        if gain < 0.0 or gain > 10.0:
            raise WorldError("%s.gain: %r outside 0..10" % (where, gain))
        if soft_mm <= 0.0:
            raise WorldError("%s.soft_mm: must be > 0" % where)
        t = math.radians(toward_deg)
        ux, uy = math.cos(t), math.sin(t)
        self.s_ux.append(ux)
        self.s_uy.append(uy)
        self.s_c.append(through[0] * ux + through[1] * uy)
        self.s_soft.append(soft_mm)
        self.s_gain.append(gain)
        self.lit = True

    def add_lamp(self, at, gain, reach_mm=1500.0, where="light.lamps"):
        if len(self.m_gain) >= MAX_LIGHTS:
            raise WorldError("%s: more than %d" % (where, MAX_LIGHTS))
        if gain < 0.0 or gain > 10.0:
            raise WorldError("%s.gain: %r outside 0..10" % (where, gain))
        if reach_mm <= 0.0:
            raise WorldError("%s.reach_mm: must be > 0" % where)
        self.m_x.append(at[0])
        self.m_y.append(at[1])
        self.m_reach2.append(reach_mm * reach_mm)
        self.m_gain.append(gain)
        self.lit = True

    def _parse_people(self, people):
        if not isinstance(people, list):
            raise WorldError("people: expected a list")
        for i, p in enumerate(people):
            where = "people[%d]" % i
            if not isinstance(p, dict):
                raise WorldError("%s: expected an object" % where)
            walk = p.get("walk_to")
            self.add_person(_point(p.get("at"), where + ".at"),
                            _num(p.get("radius", 220.0), where + ".radius"),
                            p.get("albedo", 0.35),
                            _num(p.get("echo_deg", PERSON_ECHO_DEG), where + ".echo_deg"),
                            None if walk is None else _point(walk, where + ".walk_to"), where)

    def _parse_light(self, light):
        if not isinstance(light, dict):
            raise WorldError("light: expected an object")
        g = _num(light.get("gain", 1.0), "light.gain")
        if g < 0.0 or g > 10.0:
            raise WorldError("light.gain: %r outside 0..10" % g)
        self.light_gain = g
        if g != 1.0:
            self.lit = True
        sides = light.get("sides", [])
        lamps = light.get("lamps", [])
        if not isinstance(sides, list) or not isinstance(lamps, list):
            raise WorldError("light.sides/lamps: expected lists")
        for i, side in enumerate(sides):
            where = "light.sides[%d]" % i
            if not isinstance(side, dict):
                raise WorldError("%s: expected an object" % where)
            self.add_side_light(_point(side.get("through"), where + ".through"),
                                _num(side.get("toward_deg", 0.0), where + ".toward_deg"),
                                _num(side.get("gain", 1.0), where + ".gain"),
                                _num(side.get("soft_mm", 1000.0), where + ".soft_mm"), where)
        for i, lamp in enumerate(lamps):
            where = "light.lamps[%d]" % i
            if not isinstance(lamp, dict):
                raise WorldError("%s: expected an object" % where)
            self.add_lamp(_point(lamp.get("at"), where + ".at"), _num(lamp.get("gain", 0.5), where + ".gain"),
                          _num(lamp.get("reach_mm", 1500.0), where + ".reach_mm"), where)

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
        if "people" in d:
            w._parse_people(d["people"])
        if "light" in d:
            w._parse_light(d["light"])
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
        people = len(self.p_x) > 0
        lit = self.lit
        for k in range(n):
            acc = 0.0
            f = (k + 0.5) / n           # how far through the revolution (walking people)
            for j in range(sub):
                phi = heading_rad + (k + (j + 0.5) / sub - 0.5) * step
                if phi < 0:
                    phi += _TWO_PI
                ux = math.cos(phi)
                uy = math.sin(phi)
                hit = self._cast(x, y, ux, uy, sectors[int(phi * sector_w) % 72])
                body = None
                if people:
                    body = self._cast_person(x, y, ux, uy, f, 1e30 if hit is None else hit[0])
                if body is not None:
                    t, i, cos_inc = body
                    v = self.p_albedo[i] * (SHADE_FLAT + (1.0 - SHADE_FLAT) * cos_inc)
                elif hit is not None:
                    t, i, s_mm, cos_inc, _ = hit
                    v = self._albedo_at(i, s_mm) * (SHADE_FLAT + (1.0 - SHADE_FLAT) * cos_inc)
                else:
                    continue
                if lit:
                    v *= self._light_at(x + t * ux, y + t * uy)
                acc += v
            line_out[k] = LINE_BLACK_COUNTS + int(acc * span + 0.5)
            if k % chunk == chunk - 1:
                yield k
        self._blur(line_out)
        yield n
        for _ in self._render_sonar(x, y, sonar_out, sectors, sector_w, heading_rad, chunk):
            yield n

    def _cast_person(self, x, y, ux, uy, f, best_t):
        """The nearest person the ray from (x, y) along (ux, uy) meets before ``best_t`` mm, with
        each walker ``f`` of the way along its walk: (t_mm, person index, |cos incidence|) or None."""
        best = -1
        cos_best = 0.0
        for j in range(len(self.p_x)):
            cx = self.p_x[j] + f * self.p_dx[j] - x
            cy = self.p_y[j] + f * self.p_dy[j] - y
            b = cx * ux + cy * uy
            if b <= 0.0:
                continue
            r = self.p_r[j]
            d2 = cx * cx + cy * cy - b * b
            r2 = r * r
            if d2 >= r2:
                continue
            h = math.sqrt(r2 - d2)
            t = b - h
            if t <= 1.0 or t >= best_t:
                continue
            best_t = t
            best = j
            cos_best = h / r
        if best < 0:
            return None
        return best_t, best, cos_best

    def _light_at(self, px, py):
        """The light's gain on the surface point (px, py) (see the module docstring)."""
        g = self.light_gain
        for k in range(len(self.s_gain)):
            ramp = (px * self.s_ux[k] + py * self.s_uy[k] - self.s_c[k]) / self.s_soft[k] + 0.5
            if ramp < 0.0:
                ramp = 0.0
            elif ramp > 1.0:
                ramp = 1.0
            g *= 1.0 + (self.s_gain[k] - 1.0) * ramp
        for k in range(len(self.m_gain)):
            dx = px - self.m_x[k]
            dy = py - self.m_y[k]
            r2 = self.m_reach2[k]
            g += self.m_gain[k] * r2 / (r2 + dx * dx + dy * dy)
        return g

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
        people = len(self.p_x) > 0
        for k in range(m):
            phi = heading_rad + k * step
            ux = math.cos(phi)
            uy = math.sin(phi)
            hit = self._cast(x, y, ux, uy, sectors[int(phi * sector_w) % 72])
            r = 0
            body = None
            if people:
                body = self._cast_person(x, y, ux, uy, k / m, 1e30 if hit is None else hit[0])
            if body is not None:
                # a soft body: an echo only near its normal; elsewhere the ping is lost on it
                t, i, cos_inc = body
                if t <= SONAR_MAX_MM and cos_inc >= self.p_echo_cos[i]:
                    r = int(t + 0.5)
            elif hit is not None:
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
        """Distance from (x, y) to the nearest segment or person, negative inside a box or person."""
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
        for j in range(len(self.p_x)):
            # a person: the distance to the path it walks (a point when standing), less its radius
            px, py, dx, dy = self.p_x[j], self.p_y[j], self.p_dx[j], self.p_dy[j]
            l2 = dx * dx + dy * dy
            t = 0.0 if l2 <= 0.0 else ((x - px) * dx + (y - py) * dy) / l2
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            ex = px + t * dx - x
            ey = py + t * dy - y
            d = math.sqrt(ex * ex + ey * ey) - self.p_r[j]
            if d < 0.0:
                return d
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
        within MOVE_REFINE_MM, and where it still fits once the board reports it in whole mm:
        stopped a fraction of a mm from the contact, rounding could put the robot's footprint
        into what it touched, and from a pose that is not free it does not move at all —
        the robot would be stuck there for every move after).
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
                # back along the path, MOVE_REFINE_MM at a time, until the whole-mm pose fits
                back = MOVE_REFINE_MM / length
                while good > 0.0 and not self.free(round(x0 + good * dx), round(y0 + good * dy),
                                                   radius_mm):
                    good = max(0.0, good - back)
                return x0 + good * dx, y0 + good * dy, True
            good = f
        return x1, y1, False

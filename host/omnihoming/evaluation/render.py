"""The virtual board's scan of a world, computed on the host with numpy: the same bytes, faster.

The generated scenes (``scenes.scan_at``: the bench's and the evaluation's sets) are rendered by
the virtual board's own physics, ``boards/virtual/world.py`` (ray casting, shading, light, people,
blur, the sonar's cone) and read through ``boards/virtual/sensors.py`` (illumination drift, the
ADC's noise and E11 codes, the sonar's range noise, one xorshift32 stream). That code is written
for the board: one ray and one sample at a time, in integers where it can. Here the same
arithmetic runs over every ray at once (numpy's float64 operations round as CPython's floats do,
one operation at a time, in the same order; the sines and cosines are ``math``'s), and the
sensors' noise stream is drawn in one tight loop. ``profiles`` is byte for byte
``World.render``, and ``scan`` byte for byte ``sensors.simulate_scan`` of a fresh ``sensors.Rig``
— ``tests/test_evaluation_render.py`` checks both on rooms with boxes, people (standing and
walking), side lights and lamps, at many headings. The board and everything that drives it keep
using ``world.py`` and ``sensors.py`` themselves; this module is the host's only.
"""

import math
from array import array

import numpy as np

from omnihoming.fw import sensors, world as world_mod

_TWO_PI = 2.0 * math.pi
_N_SECTORS = 72  # world.World.render_steps' sector table
#: Rays computed at once: bounds the (rays x segments) arrays at about 4 MB each.
_RAYS_PER_BLOCK_ELEMS = 1 << 19


def _f64(a):
    """An ``array('f')`` (or ``'H'``) as float64: the exact values CPython reads out of it."""
    return np.array(a, dtype=np.float64)


class _Geometry:
    """The world's segments, panels, people and lights as float64 arrays."""

    def __init__(self, w):
        self.ax, self.ay, self.bx, self.by = _f64(w.ax), _f64(w.ay), _f64(w.bx), _f64(w.by)
        self.ex = self.bx - self.ax
        self.ey = self.by - self.ay
        self.length = np.sqrt(self.ex * self.ex + self.ey * self.ey)
        self.albedo = _f64(w.albedo)
        self.pan_first = np.array(w.pan_first, dtype=np.int64)
        self.pan_count = np.array(w.pan_count, dtype=np.int64)
        self.pan_end = _f64(w.pan_end)
        self.pan_albedo = _f64(w.pan_albedo)
        self.people = [(w.p_x[j], w.p_y[j], w.p_dx[j], w.p_dy[j], w.p_r[j], w.p_albedo[j],
                        w.p_echo_cos[j]) for j in range(len(w.p_x))]
        self.lit = w.lit
        self.light_gain = w.light_gain
        self.sides = [(w.s_ux[k], w.s_uy[k], w.s_c[k], w.s_soft[k], w.s_gain[k])
                      for k in range(len(w.s_gain))]
        self.lamps = [(w.m_x[k], w.m_y[k], w.m_reach2[k], w.m_gain[k]) for k in range(len(w.m_gain))]


def _cast(g, x, y, ux, uy, allowed):
    """``World._cast`` of every ray (``ux``, ``uy``: float64 arrays) over the segments ``allowed``
    (rays x segments, bool: the ray's sector's list): (hit, t, segment, s along it 0..1). The
    nearest admissible hit wins, the first segment among equal distances (as the loop's strict
    ``t >= best_t`` test keeps the first)."""
    n = len(ux)
    hit = np.zeros(n, dtype=bool)
    best_t = np.zeros(n)
    best_i = np.zeros(n, dtype=np.int64)
    best_s = np.zeros(n)
    step = max(1, _RAYS_PER_BLOCK_ELEMS // max(1, len(g.ax)))
    wx = g.ax - x
    wy = g.ay - y
    t_num = wx * g.ey - wy * g.ex  # per segment: the loop's (wx * ey - wy * ex), the same floats
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for a in range(0, n, step):
            b = min(n, a + step)
            u = ux[a:b, None]
            v = uy[a:b, None]
            den = u * g.ey
            den -= v * g.ex
            t = t_num / den
            s = wx * v
            s -= wy * u
            s /= den
            ok = np.abs(den) >= 1e-9
            ok &= allowed[a:b]
            ok &= t > 1.0
            ok &= t < 1e30
            ok &= s >= 0.0
            ok &= s <= 1.0
            t[~ok] = np.inf
            i = np.argmin(t, axis=1)
            rows = np.arange(b - a)
            got = ok[rows, i]
            hit[a:b] = got
            best_t[a:b] = np.where(got, t[rows, i], 0.0)
            best_i[a:b] = i
            best_s[a:b] = s[rows, i]
    return hit, best_t, best_i, best_s


def _surface(g, ux, uy, hit, seg, s):
    """Per ray: (s_mm along the segment, |cos incidence|, the segment's length, the albedo there)
    of the segment hit (``World._cast``'s tail and ``World._albedo_at``); arbitrary where no hit."""
    length = g.length[seg]
    ex, ey = g.ex[seg], g.ey[seg]
    s_mm = s * length
    cos_inc = np.abs((ux * ey - uy * ex) / length)
    alb = g.albedo[seg].copy()
    for i in np.unique(seg[hit]):
        count = int(g.pan_count[i])
        if not count:
            continue
        first = int(g.pan_first[i])
        ends = g.pan_end[first:first + count]
        rays = np.nonzero(hit & (seg == i))[0]
        # the first panel whose end lies beyond s_mm (ends never decrease): its albedo, else the
        # segment's
        k = np.searchsorted(ends, s_mm[rays], side="right")
        inside = k < count
        alb[rays[inside]] = g.pan_albedo[first + k[inside]]
    return s_mm, cos_inc, length, alb


def _cast_people(g, x, y, ux, uy, f, best_t):
    """``World._cast_person`` of every ray, walkers ``f`` (per ray) of the way along: (body hit,
    t, person, |cos incidence|); people in turn, each taking the rays it meets nearer than the
    nearest so far (strictly: the first person among equal distances, as the loop)."""
    n = len(ux)
    body = np.zeros(n, dtype=bool)
    who = np.zeros(n, dtype=np.int64)
    cos_b = np.zeros(n)
    best_t = best_t.copy()
    with np.errstate(invalid="ignore"):
        for j, (px, py, pdx, pdy, r, _alb, _echo) in enumerate(g.people):
            cx = px + f * pdx - x
            cy = py + f * pdy - y
            b = cx * ux + cy * uy
            d2 = cx * cx + cy * cy - b * b
            r2 = r * r
            h = np.sqrt(r2 - d2)
            t = b - h
            ok = (b > 0.0) & (d2 < r2) & (t > 1.0) & (t < best_t)
            best_t = np.where(ok, t, best_t)
            body |= ok
            who[ok] = j
            cos_b = np.where(ok, h / r, cos_b)
    return body, best_t, who, cos_b


def _light(g, px, py):
    """``World._light_at`` of every surface point (px, py)."""
    out = np.full(px.shape, g.light_gain)
    for ux, uy, c, soft, gain in g.sides:
        ramp = (px * ux + py * uy - c) / soft + 0.5
        ramp = np.minimum(np.maximum(ramp, 0.0), 1.0)
        out = out * (1.0 + (gain - 1.0) * ramp)
    for mx, my, r2, gain in g.lamps:
        dx = px - mx
        dy = py - my
        out = out + gain * r2 / (r2 + dx * dx + dy * dy)
    return out


def _sector_table(w, x, y):
    """sectors x segments: segment i is in sector k's list (``World._sectors``)."""
    table = np.zeros((_N_SECTORS, len(w.ax)), dtype=bool)
    for k, segs in enumerate(w._sectors(x, y, _N_SECTORS)):
        table[k, segs] = True
    return table


def _cosines(phi):
    values = phi.tolist()
    return (np.fromiter(map(math.cos, values), np.float64, len(values)),
            np.fromiter(map(math.sin, values), np.float64, len(values)))


def _line(table, g, x, y, n, heading_rad):
    """The clean line profile before the blur (``World.render_steps``' first loop), int64."""
    sub = world_mod.LINE_SUBRAYS
    step = _TWO_PI / n
    span = world_mod.LINE_SPAN_COUNTS / sub
    flat = world_mod.SHADE_FLAT
    k = np.arange(n, dtype=np.float64)
    f = (k + 0.5) / n
    acc = np.zeros(n)
    for j in range(sub):
        phi = heading_rad + (k + (j + 0.5) / sub - 0.5) * step
        phi = np.where(phi < 0, phi + _TWO_PI, phi)
        ux, uy = _cosines(phi)
        sector = (phi * (72.0 / _TWO_PI)).astype(np.int64) % _N_SECTORS
        hit, t, seg, s = _cast(g, x, y, ux, uy, table[sector])
        _s_mm, cos_inc, _len, alb = _surface(g, ux, uy, hit, seg, s)
        v = alb * (flat + (1.0 - flat) * cos_inc)
        if g.people:
            body, tb, who, cos_b = _cast_people(g, x, y, ux, uy, f, np.where(hit, t, 1e30))
            p_alb = np.array([p[5] for p in g.people])
            v = np.where(body, p_alb[who] * (flat + (1.0 - flat) * cos_b), v)
            t = np.where(body, tb, t)
            hit = hit | body
        if g.lit:
            v = v * _light(g, x + t * ux, y + t * uy)
        acc = acc + np.where(hit, v, 0.0)
    return world_mod.LINE_BLACK_COUNTS + (acc * span + 0.5).astype(np.int64)


def _blur(line):
    """``World._blur``: the circular binomial blur of the original values, in integers."""
    kern = world_mod.BLUR_KERNEL
    out = kern[3] * line
    for d in (1, 2, 3):
        out = out + kern[3 - d] * (np.roll(line, d) + np.roll(line, -d))
    return (out + (1 << (world_mod.BLUR_SHIFT - 1))) >> world_mod.BLUR_SHIFT


def _sonar(table, g, x, y, m, heading_rad):
    """``World._render_sonar``: each ray's echo, then the nearest within the cone."""
    step = _TWO_PI / m
    k = np.arange(m, dtype=np.float64)
    phi = heading_rad + k * step
    ux, uy = _cosines(phi)
    sector = (phi * (72.0 / _TWO_PI)).astype(np.int64) % _N_SECTORS
    hit, t, seg, s = _cast(g, x, y, ux, uy, table[sector])
    s_mm, cos_inc, length, _alb = _surface(g, ux, uy, hit, seg, s)
    cos_max = math.cos(math.radians(world_mod.SONAR_MAX_INCIDENCE_DEG))
    corner = world_mod.SONAR_CORNER_MM
    echo = hit & (t <= sensors.SONAR_MAX_MM) & ((cos_inc >= cos_max) | (s_mm < corner)
                                                | (length - s_mm < corner))
    r = np.where(echo, t, 0.0)
    if g.people:
        body, tb, who, cos_b = _cast_people(g, x, y, ux, uy, k / m, np.where(hit, t, 1e30))
        echo_cos = np.array([p[6] for p in g.people])
        soft = body & (tb <= sensors.SONAR_MAX_MM) & (cos_b >= echo_cos[who])
        r = np.where(body, np.where(soft, tb, 0.0), r)
        echo = np.where(body, soft, echo)
    raw = np.where(echo, (r + 0.5).astype(np.int64), 0)
    half = int(world_mod.SONAR_CONE_DEG * m / 720.0 + 0.5)
    big = np.iinfo(np.int64).max
    seen = np.where(raw > 0, raw, big)
    best = seen.copy()
    for d in range(1, half + 1):
        best = np.minimum(best, np.minimum(np.roll(seen, d), np.roll(seen, -d)))
    return np.where(best == big, 0, best)


def profiles(w, x, y, n_line=sensors.SAMPLES_PER_REV, n_sonar=720, heading_rad=0.0):
    """``World.render``'s clean profiles seen from (x, y) (floats, mm) at ``heading_rad``:
    (line, sonar) as ``array('H')`` of ``n_line`` and ``n_sonar`` samples, the same bytes."""
    if heading_rad < 0.0 or heading_rad >= _TWO_PI:
        heading_rad = heading_rad % _TWO_PI
    g = _Geometry(w)
    table = _sector_table(w, x, y)
    line = _blur(_line(table, g, x, y, n_line, heading_rad))
    sonar = _sonar(table, g, x, y, n_sonar, heading_rad)
    return array("H", line.tolist()), array("H", sonar.tolist())


def scan(w, pose_mm, seed=1, heading_cdeg=0, sonar_step_samples=10, max_mm=sensors.SONAR_MAX_MM):
    """``sensors.simulate_scan(sensors.Rig(w, pose_mm, seed=seed, heading_cdeg=heading_cdeg))``:
    one revolution read from the index, (intensity, ranges) as ``array('H')``, the same bytes."""
    rig = sensors.Rig(None, seed=seed, heading_cdeg=heading_cdeg)  # the noise stream, drift drawn
    spr = rig.turntable.samples_per_rev
    line, sonar = profiles(w, float(pose_mm[0]), float(pose_mm[1]), spr, len(rig.sonar_clean),
                           rig.heading_cdeg * 0.00017453292519943295)
    return read(rig, line, sonar, sonar_step_samples, max_mm)


def read(rig, line, sonar, sonar_step_samples=10, max_mm=sensors.SONAR_MAX_MM):
    """``sensors.simulate_scan`` of ``rig`` (fresh: at the index, its noise stream as constructed)
    seeing the clean profiles ``line`` and ``sonar``: the line sensor's reads and the pings in
    their order on the one noise stream."""
    spr = len(line)
    n = len(sonar)
    pings = range(0, spr, sonar_step_samples)
    # the clean echo each ping reads (Sonar._clean), and whether it draws noise (a non-zero echo)
    clean = []
    for i in pings:
        k = (i * n * 2 + spr) // (2 * spr)
        clean.append(sonar[k - n if k >= n else k])
    # the draws, in call order: 4 per line read, 4 more after the read of a ping with an echo
    draws = 4 * spr + 4 * sum(1 for r in clean if r)
    top = (stream(rig.prng.state, draws) >> 20).reshape(-1, 4).sum(axis=1)
    gauss = ((top - 8190) * 1000) // 2365   # Noise.gauss_x1000 (floor division, as Python's)
    # which gauss each read takes: sample i's line read, then its ping's when it echoes
    extra = np.zeros(spr, dtype=np.int64)
    echo_at = [i for i, r in zip(pings, clean) if r]
    extra[echo_at] = 1
    before = np.concatenate(([0], np.cumsum(extra)[:-1]))
    g_line = gauss[np.arange(spr) + before]
    v = (np.array(line, dtype=np.int64) * rig.gain_q12 + 2048) >> 12
    v = v + rig.offset_counts + (g_line * sensors.LINE_NOISE_X100 + 50000) // 100000
    v = np.clip(v, 0, 4095)
    code = (v & ~0x3FF) | 0x200
    band = sensors.ADC_SPIKE_BAND
    v = np.where((v - code >= -band) & (v - code <= band), code, v)
    ranges = []
    for i, r in zip(pings, clean):
        if r:
            g = int(gauss[i + before[i] + 1])
            r += (g * (sensors.SONAR_NOISE_MM * 1000 + r * sensors.SONAR_NOISE_PERMILLE)) // 1000000
        ranges.append(r if 0 < r <= max_mm else 0)
    return array("H", v.tolist()), array("H", ranges)


#: Draws of the noise stream per lane of ``stream`` (see there).
_LANE = 96
_jump = []


def _xorshift32(x):
    x ^= (x << 13) & 0xFFFFFFFF
    x ^= x >> 17
    x ^= (x << 5) & 0xFFFFFFFF
    return x


def _jump_columns():
    """xorshift32 applied ``_LANE`` times, as a matrix over GF(2) (the generator is linear: each
    step XORs shifted copies of the state): column b is the image of the state 1 << b."""
    if not _jump:
        cols = []
        for b in range(32):
            x = 1 << b
            for _ in range(_LANE):
                x = _xorshift32(x)
            cols.append(x)
        _jump.append(cols)
    return _jump[0]


def stream(state, n):
    """The next ``n`` states of ``sensors.xorshift32`` from ``state`` (int64 array): what ``n``
    calls of ``Noise.next`` return. Computed in lanes of ``_LANE`` draws side by side, each lane's
    first state reached by the jump matrix (``_jump_columns``) from the one before."""
    cols = _jump_columns()
    lanes = max(1, -(-n // _LANE))
    starts = []
    x = state & 0xFFFFFFFF
    for _ in range(lanes):
        starts.append(x)
        y, b = 0, 0
        while x:
            if x & 1:
                y ^= cols[b]
            x >>= 1
            b += 1
        x = y
    s = np.array(starts, dtype=np.int64)
    out = np.empty((lanes, _LANE), dtype=np.int64)
    for d in range(_LANE):
        s ^= (s << 13) & 0xFFFFFFFF
        s ^= s >> 17
        s ^= (s << 5) & 0xFFFFFFFF
        out[:, d] = s
    return out.reshape(-1)[:n]

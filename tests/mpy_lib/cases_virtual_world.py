"""Cases of the virtual board's room under the unix port (tests/test_firmware_virtual_*.py): the
firmware's own world and sensors, the answers as the tests check them."""

import binascii
import sys
from array import array

import micropython

import cases


def pose_moves(world_path):
    """The Pose of a rig at (2600, 2700): a set into a box refused, a move into the north wall,
    a plain set; each answer with the pose after it."""
    from boards.virtual import sensors

    rig = sensors.make_rig(world_path, (2600, 2700), seed=1)
    return [[rig.pose.set(3474, 4434, 9000), list(rig.pose.get())],
            [rig.pose.set(2600, 6000, 9000, True), list(rig.pose.get())],
            [rig.pose.set(1200, 2300, 4500), list(rig.pose.get())]]


def render_sums(world_path):
    """The profiles rendered at the origin facing 0: their sums and three samples."""
    from boards.virtual import world

    w = world.World.load(world_path)
    line = array("H", bytes(7200))
    sonar = array("H", bytes(1440))
    w.render(0.0, 0.0, line, sonar)
    return [sum(line), sum(sonar), line[0], line[900], sonar[0]]


def scan_crcs(world_path, seeds):
    """For each seed, a fresh rig of the world at the origin scanned twice: the CRC-32 of each
    scan's intensity profile XOR that of its range profile."""
    from boards.virtual import sensors, world

    out = []
    for seed in seeds:
        w = world.World.load(world_path)
        rig = sensors.Rig(w, None, seed=seed)
        crcs = []
        for _ in range(2):
            i, r = sensors.simulate_scan(rig)
            crcs.append(binascii.crc32(bytes(i)) ^ binascii.crc32(bytes(r)))
        out.append(crcs)
    return out


def _sensor_steps(tt, line, sonar, clock):
    acc = 0
    for i in range(4000):
        acc += line.read()
        if i % 10 == 0:
            acc += sonar.ping_mm(10000) + sonar.cycle_us(10000)
        tt.advance()
        if tt.at_index():
            acc += 1
        acc += clock.ticks_diff(clock.ticks_us(), 7)
        clock.sleep_us(3)
    return acc


def sensor_steps_allocation(world_path):
    """4000 steps of the per-step sensor calls (line read, a ping every 10 steps, advance, index,
    ticks, sleep) once, then again with the heap locked: 'no allocation' or 'allocated'."""
    from boards.virtual import sensors, world

    w = world.World.load(world_path)
    rig = sensors.Rig(w, None, seed=1)
    tt, line, sonar, clock = rig.turntable, rig.line, rig.sonar, rig.clock
    _sensor_steps(tt, line, sonar, clock)
    res = 'allocated'
    micropython.heap_lock()
    try:
        _sensor_steps(tt, line, sonar, clock)
        res = 'no allocation'
    except MemoryError:
        res = 'allocated'
    micropython.heap_unlock()
    return res


def rig_drops_ray_caster(world_path):
    """A board's rig (make_rig, as hw.py calls it) at the origin, then moved to (3500, 2500):
    [world.py unloaded after the first render, unloaded after the second, the profiles changed,
    the pose after the move]."""
    from boards.virtual import sensors

    rig = sensors.make_rig(world_path, None, seed=1)
    a = bytes(rig.line_clean)
    gone = 'boards.virtual.world' not in sys.modules
    rig.pose.set(3500, 2500)
    b = bytes(rig.line_clean)
    return [gone, 'boards.virtual.world' not in sys.modules, a != b, list(rig.pose.get())]


if __name__ == "__main__":
    cases.main(globals())

"""Cases of the virtual board's room under the unix port (tests/test_firmware_virtual_*.py): the
firmware's own world and sensors, the answers as the tests check them."""

from array import array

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


if __name__ == "__main__":
    cases.main(globals())

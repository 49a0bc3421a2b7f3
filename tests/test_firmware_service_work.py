"""The board answers while it works (firmware/service.py, boards/virtual/sensors.py) under the
real MicroPython unix port: a pose change only starts the virtual board's render, which the
service loop does in slices when no byte is waiting; retries of one POSE_REQ are answered without
placing the robot again; a scan after a pose change sees that pose's whole profiles.

The render of the default world costs ~0.1 s of ray casting on an idle machine and seconds on a
loaded one; before this, the board rendered inside its answer to POSE_REQ, and once per retry of
it, so a host that retried every 50 ms kept it busy for (render time)² / 50 ms.
"""

import json

import pytest

from conftest import FIRMWARE_DIR, run_micropython

from omnihoming.link import decode_all, encode_frame

DEFAULT_WORLD = FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json"
#: every test here runs the firmware under the unix port (a second or more each)
pytestmark = pytest.mark.slow

POSE = (3000, 2200, 4500)  # a free place of the default world (x mm, y mm, heading cdeg)

# The service, with hw.pose.set and hw.work counted; the counts go to stderr at the end (stdout is
# the binary link), and so does the number of slices done when each INFO was sent.
SERVE = "serve_virtual_counted"  # tests/mpy_lib/serve_virtual_counted.py


@pytest.fixture
def rig(tmp_path, monkeypatch):
    def write(pose=None):
        doc = {"world": str(DEFAULT_WORLD), "seed": 1}
        if pose is not None:
            doc["pose_mm"] = [pose[0], pose[1]]
            doc["heading_cdeg"] = pose[2]
        path = tmp_path / "virtual_rig.json"
        path.write_text(json.dumps(doc))
        monkeypatch.setenv("OMNIHOMING_RIG", str(path))
    return write


def serve(stdin):
    proc = run_micropython(SERVE, stdin=stdin, check=False)
    assert proc.returncode in (0, 1), proc.stderr.decode(errors="replace")
    packets, _ = decode_all(proc.stdout)
    return packets, proc.stderr.decode().splitlines()


def scan_cmd(seq):
    return encode_frame("SCAN", seq, flags=0, sonar_step_ddeg=0, edge_threshold_q8=0,
                        lowpass_half_width=0, progress_every_ddeg=0)


def features(packets):
    return [r for p in packets if p.type == "FEATURES" for r in p.fields["records"]]


@pytest.mark.slow
def test_retries_of_one_pose_request_place_the_robot_once(rig):
    # five copies of one POSE_REQ (one seq: the host's tries), then a new one (seq 8): six
    # answers, all with the pose asked for, and two placements, not six
    rig()
    set_to = encode_frame("POSE_REQ", 7, op=1, x_mm=POSE[0], y_mm=POSE[1], heading_cdeg=POSE[2])
    again = encode_frame("POSE_REQ", 8, op=1, x_mm=POSE[0], y_mm=POSE[1], heading_cdeg=POSE[2])
    packets, log = serve(set_to * 5 + again)
    poses = [(p.fields["x_mm"], p.fields["y_mm"], p.fields["heading_cdeg"], p.fields["flags"])
             for p in packets if p.type == "POSE"]
    assert poses == [POSE + (0,)] * 6
    assert log[-1].startswith("set 2 ")


def test_a_refused_pose_is_refused_again_on_a_retry(rig):
    # a place inside the room's wall: refused (blocked) by the first try; the retry says the same
    rig()
    blocked = encode_frame("POSE_REQ", 3, op=1, x_mm=-50000, y_mm=0, heading_cdeg=0)
    packets, log = serve(blocked * 3)
    flags = [p.fields["flags"] for p in packets if p.type == "POSE"]
    assert flags == [1, 1, 1] and log[-1].startswith("set 1 ")


def test_a_command_waiting_is_answered_before_the_render_goes_on(rig):
    # POSE_REQ and INFO_REQ arrive together: the render the pose started has done no slice when
    # INFO is sent (a slice runs only when no byte is waiting); then the stream ends, and with it
    # the service, at its first idle slice
    rig()
    packets, log = serve(encode_frame("POSE_REQ", 1, op=1, x_mm=POSE[0], y_mm=POSE[1],
                                      heading_cdeg=POSE[2]) + encode_frame("INFO_REQ", 2))
    assert [p.type for p in packets] == ["POSE", "INFO"]
    assert log == ["info after 0 slices", "set 1 work 0"]


@pytest.mark.slow
def test_a_scan_right_after_a_pose_change_is_the_scan_of_a_board_started_there(rig):
    # the first scan of a fresh board draws the same noise whatever its pose (seed 1), so a board
    # that booted at POSE (its render done at boot) and one placed there by POSE_REQ with SCAN in
    # the same breath (the render finished by the scan, before the turntable moves) agree exactly
    rig(POSE)
    there, _ = serve(scan_cmd(1))
    rig()
    moved, log = serve(encode_frame("POSE_REQ", 1, op=1, x_mm=POSE[0], y_mm=POSE[1],
                                    heading_cdeg=POSE[2]) + scan_cmd(2) + encode_frame("INFO_REQ", 3))
    # the INFO_REQ waiting meanwhile is answered by the scan's poll: after ACK, before SCAN_END
    assert [p.type for p in moved if p.type in ("POSE", "ACK", "SCAN_END", "INFO")] == \
        ["POSE", "ACK", "INFO", "SCAN_END"]
    # 3600 samples in slices of 60, the blur, 720 sonar rays twice in slices of 60: 60 + 1 + 24
    # slices, and the call that finds the render done, all before the turntable moved
    assert log[-1] == "set 1 work 86"
    assert len(features(there)) > 10 and features(moved) == features(there)
    end_there = [p.fields for p in there if p.type == "SCAN_END"][0]
    end_moved = [p.fields for p in moved if p.type == "SCAN_END"][0]
    assert end_moved["set_crc"] == end_there["set_crc"]


def test_info_during_the_work_before_a_scan_says_scanning(rig):
    # SCAN, then INFO_REQ while the board still renders the new pose before turning: INFO has the
    # scanning bit (status bit 0) and no scan held yet
    rig()
    packets, _ = serve(encode_frame("POSE_REQ", 1, op=1, x_mm=POSE[0], y_mm=POSE[1],
                                    heading_cdeg=POSE[2]) + scan_cmd(2) + encode_frame("INFO_REQ", 3)
                       + encode_frame("STOP", 4))
    kinds = [p.type for p in packets]
    assert kinds[:3] == ["POSE", "ACK", "INFO"]
    assert packets[2].fields["status"] & 1
    # STOP during that work: acknowledged, and the scan ends as stopped (ERROR STOPPED, code 4)
    assert kinds[3] == "ACK" and packets[3].fields["acked_type"] == 0x03
    assert packets[4].type == "ERROR" and packets[4].fields["code"] == 4
    assert packets[4].fields["scan_id"] == 1

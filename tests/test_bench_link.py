"""The ``link`` bench section (quick mode): its figures are computed from what they claim."""

import math

import pytest

from omnihoming.bench import link, sections

#: every test here takes seconds: left out of `make test-fast` (README, under "Layout")
pytestmark = pytest.mark.slow


def test_link_section_is_registered_and_consistent():
    assert dict(sections())["link"] is link
    r = link.run(quick=True)
    s = r["stream"]
    # 3600 intensity + 360 range samples, 120 per RAW frame (PROTOCOL.md): 30 + 3 frames
    assert s["raw_frames"] == 3600 // 120 + 360 // 120
    # 13 features per FEATURES frame
    assert s["feature_frames"] == math.ceil(s["features"] / 13)
    # ACK + 8 PROGRESS + FEATURES + SCAN_END + RAW frames
    assert s["frames_per_scan"] == 1 + 8 + s["feature_frames"] + 1 + s["raw_frames"]
    w = r["wire_bytes_typical_scan"]
    assert w["features_stream_bytes"] + w["raw_profiles_bytes"] == s["bytes_per_scan"]
    assert w["feature_record_bytes"] == 18 * s["features"]
    assert r["decode_1pct_frames_corrupted_all_intact_out"] is True
    assert r["decode_clean_MBps"] > 0
    mpy = r["board_encode_unix_port"]
    assert set(mpy) == {"features_frame_13_us", "raw_frame_120_us", "ack_frame_us",
                        "crc32_234_bytes_us"}

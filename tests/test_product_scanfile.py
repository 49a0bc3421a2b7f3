"""omniscan/1 files: round trip, refusal of malformed files naming the field, unknown keys."""

import copy
import json

import pytest

from omnihoming.errors import BadInput
from omnihoming.scanfile import Feature, load_scan, parse_scan, save_scan

from conftest import run_homing

FEATURE = {"theta_deg": 12.3, "r_mm": 3410, "g": -0.82, "i_l": 0.4, "i_r": -1.2,
           "wc_deg": 24.0, "wm_deg": -3.5, "wsl_deg": 8.1, "wsr_deg": 2.2}
# docs/METHOD.md "Scan file" example, with profiles sized 360/step.
DOC = {
    "format": "omniscan/1",
    "intensity": {"step_deg": 1.0, "samples": [2000 + i for i in range(360)]},
    "range": {"step_deg": 1.0, "max_mm": 10000, "samples_mm": [3000] * 360},
    "features": [FEATURE, dict(FEATURE, theta_deg=200.0, g=0.5)],
    "meta": {"board": "virtual", "scan_id": 7, "pose": {"x_mm": 10, "y_mm": -20}},
}


def test_round_trip_keeps_every_field(tmp_path):
    scan = parse_scan(copy.deepcopy(DOC))
    path = tmp_path / "a.json"
    save_scan(path, scan)
    again = load_scan(path)
    assert again.features == scan.features
    assert again.intensity == DOC["intensity"]["samples"]
    assert again.ranges_mm == DOC["range"]["samples_mm"]
    assert again.meta == DOC["meta"]
    assert again.true_position_mm() == (10.0, -20.0)
    assert again.features[0] == Feature(**FEATURE)


def test_whole_numbers_written_as_floats_are_samples_and_feature_fields_are_floats():
    # JSON writers that give every number a point (2000.0) write the same scan
    doc = copy.deepcopy(DOC)
    doc["intensity"]["samples"][3] = 2003.0
    doc["range"]["samples_mm"] = [3000.0] * 360
    doc["features"][0]["r_mm"] = 3410  # an int where a float is read
    scan = parse_scan(doc)
    assert scan.intensity == DOC["intensity"]["samples"] and scan.ranges_mm == [3000] * 360
    assert all(type(v) is int for v in scan.intensity + scan.ranges_mm)
    assert scan.features[0] == Feature(**FEATURE) and type(scan.features[0].r_mm) is float


def test_unknown_keys_are_ignored():
    doc = copy.deepcopy(DOC)
    doc["future"] = {"x": 1}
    doc["features"][0]["extra"] = "ignored"
    doc["range"]["units"] = "mm"
    assert parse_scan(doc).features[0] == Feature(**FEATURE)


def _mutate(path, value):
    doc = copy.deepcopy(DOC)
    node = doc
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


# (mutation path, new value or KeyError = delete it, the field name the message must carry)
MALFORMED = [
    (("format",), KeyError, "format"),
    (("format",), "omniscan/2", "format"),
    (("intensity",), [1, 2], "intensity"),
    (("intensity", "step_deg"), KeyError, "intensity.step_deg"),
    (("intensity", "step_deg"), 0.7, "intensity.step_deg"),  # 360/0.7 not whole
    (("intensity", "step_deg"), -1, "intensity.step_deg"),
    (("intensity", "samples"), [1, 2, 3], "intensity.samples"),
    (("intensity", "samples"), "abc", "intensity.samples"),
    (("range", "step_deg"), "1", "range.step_deg"),
    (("range", "max_mm"), 0, "range.max_mm"),
    (("range", "samples_mm"), KeyError, "range.samples_mm"),
    (("features",), {"a": 1}, "features"),
    (("features", 0), 5, "features[0]"),
    (("meta",), [1], "meta"),
    (("meta", "pose"), "here", "meta.pose"),
    (("meta", "pose", "x_mm"), "0", "meta.pose.x_mm"),
] + [(("features", 1, name), KeyError, "features[1].%s" % name) for name in FEATURE] + [
    (("features", 0, "theta_deg"), 360.0, "features[0].theta_deg"),
    (("features", 0, "theta_deg"), -0.1, "features[0].theta_deg"),
    (("features", 0, "r_mm"), -5, "features[0].r_mm"),
    (("features", 0, "r_mm"), 20000, "features[0].r_mm"),  # above range.max_mm
    (("features", 0, "g"), None, "features[0].g"),
    (("features", 0, "g"), True, "features[0].g"),
    (("features", 0, "wm_deg"), 181, "features[0].wm_deg"),
    (("features", 0, "wc_deg"), "wide", "features[0].wc_deg"),
    # a profile's samples are whole numbers within their range, the first one that is not named
    (("intensity", "samples", 5), True, "intensity.samples[5]"),
    (("intensity", "samples", 5), 2000.5, "intensity.samples[5]"),
    (("intensity", "samples", 5), -1, "intensity.samples[5]"),
    (("intensity", "samples", 5), 65536, "intensity.samples[5]"),
    (("intensity", "samples", 5), 10 ** 400, "intensity.samples[5]"),
    (("range", "samples_mm", 359), None, "range.samples_mm[359]"),
]


@pytest.mark.parametrize("path,value,field", MALFORMED,
                         ids=["%s=%s" % (".".join(map(str, m[0])), "del" if m[1] is KeyError else m[1])
                              for m in MALFORMED])
def test_malformed_field_is_refused_by_name(tmp_path, path, value, field):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(_mutate(path, value)))
    with pytest.raises(BadInput) as info:
        load_scan(f)
    msg = str(info.value)
    assert "'%s'" % field in msg
    assert str(f) in msg


def test_range_samples_value_out_of_range_named_with_index(tmp_path):
    doc = copy.deepcopy(DOC)
    doc["range"]["samples_mm"][17] = 10001  # above max_mm 10000
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(BadInput, match=r"range\.samples_mm\[17\]"):
        load_scan(f)


@pytest.mark.parametrize("content,why", [
    (b"", "not JSON"), (b"{", "not JSON"), (b"\xff\xfe", "not UTF-8"), (b"[1, 2]", "top level"),
    (b'{"format": "omniscan/1", "features": [{"theta_deg": NaN}]}', "not JSON"),
    (b"[" * 100000 + b"]" * 100000, "JSON"),
])
def test_not_a_scan_file(tmp_path, content, why):
    f = tmp_path / "x.json"
    f.write_bytes(content)
    with pytest.raises(BadInput, match=why):
        load_scan(f)


def test_missing_file_is_bad_input(tmp_path):
    with pytest.raises(BadInput, match="cannot read"):
        load_scan(tmp_path / "nope.json")


def test_no_features_and_no_profiles_is_refused():
    doc = {"format": "omniscan/1", "range": DOC["range"]}
    with pytest.raises(BadInput, match="'features'"):
        parse_scan(doc)


@pytest.mark.slow
def test_cli_solve_on_malformed_file_exits_2_without_traceback(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_mutate(("features", 0, "r_mm"), "far")))
    good = tmp_path / "good.json"
    good.write_text(json.dumps(DOC))
    proc = run_homing("solve", good, bad)
    assert proc.returncode == 2
    assert "features[0].r_mm" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_from_record_uses_the_wire_units():
    # PROTOCOL feature record: θ in 0.01°, g/I in Q8 σ, widths in 0.1° (edges.THETA_PER_DEG etc.).
    f = Feature.from_record((1234, 3410, -210, 102, -307, 240, -35, 81, 22))
    assert f == Feature(theta_deg=12.34, r_mm=3410.0, g=-210 / 256, i_l=102 / 256, i_r=-307 / 256,
                        wc_deg=24.0, wm_deg=-3.5, wsl_deg=8.1, wsr_deg=2.2)


def test_features_absent_are_extracted_with_the_firmware_edges():
    # A profile with two albedo steps (dark 90°..180°) and a flat wall: edges near 90° and 180°.
    intensity = [1000 if 900 <= i < 1800 else 3000 for i in range(3600)]
    doc = {"format": "omniscan/1", "intensity": {"step_deg": 0.1, "samples": intensity},
           "range": {"step_deg": 1.0, "max_mm": 10000, "samples_mm": [2500] * 360}}
    scan = parse_scan(doc)
    thetas = sorted(round(f.theta_deg) for f in scan.features)
    assert thetas == [90, 180]
    signs = {round(f.theta_deg): f.g > 0 for f in scan.features}
    assert signs == {90: False, 180: True}  # bright→dark at 90°, dark→bright at 180° (CCW)
    assert all(f.r_mm == 2500 for f in scan.features)


def test_profiles_too_short_for_the_edge_detector_are_refused_by_field():
    # 6 samples: below the edge detector's 16 (its low-pass and derivative need a neighbourhood)
    doc = {"format": "omniscan/1", "intensity": {"step_deg": 60.0, "samples": [1] * 6},
           "range": {"step_deg": 1.0, "max_mm": 10000, "samples_mm": [2500] * 360}}
    with pytest.raises(BadInput, match=r"field 'intensity.step_deg': 60.0 is above 22.5"):
        parse_scan(doc)

"""``homing world``: a changed copy of a virtual world, served by ``homing board --world``."""

import json

import pytest

from omnihoming.fw import FIRMWARE_DIR, World

from conftest import run_homing

WORLDS = FIRMWARE_DIR / "boards" / "virtual" / "worlds"


@pytest.mark.slow
def test_the_shipped_changed_copies_are_what_the_command_writes(tmp_path):
    # sparse-KIND.json: 'homing world sparse --change KIND --seed 1'; default-all.json likewise
    for src, kind in (("sparse", "people"), ("sparse", "furniture"), ("sparse", "light"),
                      ("sparse", "all"), ("default", "all")):
        out = tmp_path / ("%s-%s.json" % (src, kind))
        proc = run_homing("world", src, "--change", kind, "--seed", 1, "--out", out, "--json")
        assert proc.returncode == 0, proc.stderr
        report = json.loads(proc.stdout)
        assert report["world"] == str(out) and report["changes"]
        assert json.loads(out.read_text()) == json.loads((WORLDS / out.name).read_text())


@pytest.mark.slow
def test_a_changed_copy_keeps_the_places_and_changes_what_it_says(tmp_path):
    out = tmp_path / "w.json"
    proc = run_homing("world", WORLDS / "sparse.json", "--change", "people", "--seed", 5, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    assert "person" in proc.stderr                       # what changed, for the user
    d = json.loads(out.read_text())
    src = json.loads((WORLDS / "sparse.json").read_text())
    assert d["places"] == src["places"] and d["walls"] == src["walls"] and d["boxes"] == src["boxes"]
    assert d["people"] and d["changes"][0]["change"] in ("person", "walking person")
    w = World.from_dict(d)
    assert all(w.free(*w.places[p]) for p in ("target", "current"))
    # the same seed writes the same copy; another seed another
    again = tmp_path / "again.json"
    run_homing("world", WORLDS / "sparse.json", "--change", "people", "--seed", 5, "--out", again)
    assert again.read_text() == out.read_text()
    other = tmp_path / "other.json"
    run_homing("world", WORLDS / "sparse.json", "--change", "people", "--seed", 6, "--out", other)
    assert other.read_text() != out.read_text()


@pytest.mark.slow
def test_bad_input_is_refused_with_exit_2_naming_the_cause(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    cases = [(["nowhere.json"], "no such world file"),
             ([bad], "not valid JSON"),
             ([WORLDS / "sparse.json", "--out", WORLDS / "sparse.json"], "that is the world being changed"),
             ([WORLDS / "sparse.json", "--out", tmp_path / "no" / "dir.json"], "cannot write"),
             ([tmp_path], "not a world file (a directory"),
             (["/dev/null"], "not a world file (a directory or a device")]
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    cases.append(([empty], "no walls or boxes"))
    for args, message in cases:
        proc = run_homing("world", *args[:1], "--change", "light", *args[1:])
        assert proc.returncode == 2 and message in proc.stderr, (args, proc.stderr)
        assert "Traceback" not in proc.stderr
    proc = run_homing("world", "sparse", "--change", "weather")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr


@pytest.mark.slow
def test_the_board_serves_a_changed_copy(tmp_path, start_board):
    # a person put where the robot would stand: the board refuses that pose in the changed copy
    # and accepts it in the world as it was
    src = json.loads((WORLDS / "sparse.json").read_text())
    src["people"] = [{"at": [1500, 2000], "radius": 220}]
    path = tmp_path / "person.json"
    path.write_text(json.dumps(src))
    _, device = start_board("--world", path)
    proc = run_homing("pose", "--port", device, "--set", "1500,2000")
    assert proc.returncode == 2 and "inside an obstacle" in proc.stderr
    _, plain = start_board("--world", WORLDS / "sparse.json")
    proc = run_homing("pose", "--port", plain, "--set", "1500,2000")
    assert proc.returncode == 0, proc.stderr

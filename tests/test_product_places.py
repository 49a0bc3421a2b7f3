"""The place library: SQLite file, one transaction per write, clear refusals."""

import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import pytest

from omnihoming import cli
from omnihoming.errors import BadInput
from omnihoming.places import PlaceLibrary, check_name


def _scan(tag, n=4):
    # every omniscan/1 feature field: the library computes each place's signature from its scan
    return {"format": "omniscan/1",
            "features": [{"theta_deg": float(i), "r_mm": 1000 + i, "g": 1.0, "i_l": 0.5, "i_r": -0.5,
                          "wc_deg": 4.0, "wm_deg": 0.0, "wsl_deg": 1.0, "wsr_deg": 1.0}
                         for i in range(n)], "meta": {"tag": tag}}


def test_put_get_list_delete_round_trip(tmp_path):
    db = tmp_path / "places.sqlite"
    with PlaceLibrary(db) as lib:
        lib.put("kitchen", _scan("k"))
        lib.put("desk-2", _scan("d"))
        assert lib.names() == ["desk-2", "kitchen"]
        assert lib.get("kitchen").scan_dict() == _scan("k")
        lib.delete("kitchen")
        assert lib.names() == ["desk-2"]
        # nor is it searched by locate: its signature and feature table went with it
        assert lib.first_stage()[0] == ["desk-2"] and lib.feature_tables(["kitchen"]) == {}
    # a second process (a new connection) sees what the first committed
    with PlaceLibrary(db) as lib:
        assert lib.get("desk-2").scan_dict()["meta"] == {"tag": "d"}


def test_record_twice_needs_replace_and_keeps_creation_time(tmp_path):
    with PlaceLibrary(tmp_path / "p.sqlite") as lib:
        first = lib.put("dock", _scan("a"))
        with pytest.raises(BadInput, match="already exists"):
            lib.put("dock", _scan("b"))
        assert lib.get("dock").scan_dict()["meta"]["tag"] == "a"  # refused write changed nothing
        second = lib.put("dock", _scan("b"), replace=True)
        assert second.created_s == first.created_s
        assert second.scan_dict()["meta"]["tag"] == "b"


def test_unknown_place_names_the_known_ones(tmp_path):
    with PlaceLibrary(tmp_path / "p.sqlite") as lib:
        lib.put("alpha", _scan("a"))
        with pytest.raises(BadInput, match=r"unknown place 'beta'.*known places: alpha"):
            lib.get("beta")
        with pytest.raises(BadInput, match="unknown place"):
            lib.delete("beta")


@pytest.mark.parametrize("name", ["", "-leading-dash", "has space", "semi;colon", "x" * 65, "ü"])
def test_awkward_names_are_refused(name):
    with pytest.raises(BadInput, match="invalid place name"):
        check_name(name)


def test_missing_library_without_create_is_bad_input(tmp_path):
    with pytest.raises(BadInput, match="no place library"):
        PlaceLibrary(tmp_path / "absent.sqlite", create=False)


def test_garbage_file_is_refused_not_overwritten(tmp_path):
    db = tmp_path / "p.sqlite"
    garbage = b"this is not a database\n" * 100
    db.write_bytes(garbage)
    with pytest.raises(BadInput, match="unreadable or corrupt"):
        PlaceLibrary(db)
    assert db.read_bytes() == garbage  # the user's file is left exactly as it was


def _read_everything(db):
    """What the commands read of a library: every place's row and scan, and what locating reads."""
    with PlaceLibrary(db) as lib:
        names = lib.names()
        scans = [lib.get(n).scan_dict() for n in names]
        first = lib.first_stage()
        tables = lib.feature_tables(first[0])
    return names, scans, first, {k: v.tolist() for k, v in tables.items()}


@pytest.mark.slow
def test_a_damaged_page_is_named_wherever_it_is_or_changes_nothing_read(tmp_path):
    # Damage is found in the pages a command reads (no whole-file check on open): SQLite's own
    # page checks with cell_size_check, the scans' JSON, the locating rows' values. Each page in
    # turn is overwritten with a pattern no valid page has (page 1 is the header and schema).
    db = tmp_path / "p.sqlite"
    with PlaceLibrary(db) as lib:
        for i in range(12):
            lib.put("p%d" % i, _scan(str(i), n=100 + 10 * i))
    good = db.read_bytes()
    whole = _read_everything(db)
    named = 0
    for page in range(len(good) // 4096):
        data = bytearray(good)
        data[page * 4096:(page + 1) * 4096] = b"\xff" * 4096
        db.write_bytes(bytes(data))
        try:
            read = _read_everything(db)
        except BadInput as exc:
            assert re.search("corrupt|is damaged", str(exc)), exc
            named += 1
        else:  # a page nothing reads (free, or a leftover): what is read is what was stored
            assert read == whole, page
    assert named >= len(good) // 4096 - 2  # at most a free page or two go unread


def test_newer_layout_is_refused(tmp_path):
    import sqlite3
    db = tmp_path / "p.sqlite"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE places (name TEXT)")
    con.execute("PRAGMA user_version = 99")
    con.commit()
    con.close()
    with pytest.raises(BadInput, match="layout version 99"):
        PlaceLibrary(db)


_WRITER = textwrap.dedent("""
    import sys
    from omnihoming.places import PlaceLibrary
    lib = PlaceLibrary(sys.argv[1])
    i = 0
    sys.stdout.write("ready\\n"); sys.stdout.flush()
    while True:
        # large scans so that a write spans many pages and the kill lands inside one
        scan = {"format": "omniscan/1", "meta": {"version": i}, "features": [],
                "intensity": {"step_deg": 0.1, "samples": [i % 4096] * 3600}}
        lib.put("busy", scan, replace=True)
        lib.put("p%d" % (i % 7), scan, replace=True)
        i += 1
""")


@pytest.mark.slow
def test_library_survives_a_process_killed_mid_write(tmp_path):
    db = tmp_path / "p.sqlite"
    with PlaceLibrary(db) as lib:
        lib.put("keep", _scan("keep"))
    for round_ in range(5):
        proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(db)], stdout=subprocess.PIPE)
        assert proc.stdout.readline() == b"ready\n"
        time.sleep(0.05 + 0.03 * round_)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        with PlaceLibrary(db) as lib:  # opens, and every page it reads is whole
            assert lib.get("keep").scan_dict() == _scan("keep")
            for place in lib.list():
                scan = json.loads(place.scan_json)  # every stored scan is whole
                if place.name != "keep":
                    samples = scan["intensity"]["samples"]
                    assert len(samples) == 3600 and len(set(samples)) == 1


def test_check_new_refuses_a_recorded_name_and_accepts_a_new_one(tmp_path):
    with PlaceLibrary(tmp_path / "p.sqlite") as lib:
        lib.put("dock", _scan("a"))
        with pytest.raises(BadInput, match="already exists"):
            lib.check_new("dock")
        lib.check_new("kitchen")  # no error, and nothing stored
        assert lib.names() == ["dock"]


def test_places_names_a_row_whose_scan_has_a_bad_field_as_where_would(tmp_path, capsys):
    # another tool wrote a scan that is a JSON object but no scan: 'places' checks each listed
    # scan as where, go and locate read it (the scan file's checks), so the row is listed as
    # damaged and named, with the field, not shown as a place of 0 features
    db = tmp_path / "p.sqlite"
    with PlaceLibrary(db) as lib:
        lib.put("desk", _scan("d"))
        lib.put("dock", _scan("k"))
    con = sqlite3.connect(db)
    with con:
        con.execute("UPDATE places SET scan_json = ? WHERE name = 'dock'",
                    (json.dumps({"format": "omniscan/1", "features": 5}),))
    con.close()
    assert cli.main(["places", "--db", str(db)]) == 0
    out, err = capsys.readouterr()
    rows = {line.split()[0]: line.split()[1] for line in out.splitlines()[1:]}
    assert rows == {"desk": "4", "dock": "damaged"}
    assert ("place 'dock' in %s is damaged: its scan: field 'features': expected a list, got int 5"
            % db) in err
    assert cli.main(["places", "--db", str(db), "--json"]) == 0
    listed = {p["name"]: p for p in json.loads(capsys.readouterr().out)["places"]}
    assert listed["dock"]["damage"] == "its scan: field 'features': expected a list, got int 5"
    assert listed["desk"]["damage"] is None and listed["desk"]["features"] == 4
    with PlaceLibrary(db, create=False) as lib:  # and where's read refuses it naming the same field
        with pytest.raises(BadInput, match="place 'dock' in .*: field 'features': expected a list"):
            lib.scan("dock")

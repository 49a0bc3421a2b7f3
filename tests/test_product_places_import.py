"""Bulk use of the place library: import from files, signatures, layout upgrade, quick listing."""

import json
import sqlite3

import numpy as np
import pytest

from omnihoming.method import signature as sg
from omnihoming.cli import main
from omnihoming.errors import BadInput
from omnihoming.places import SCHEMA_VERSION, PlaceLibrary
from omnihoming.scanfile import parse_scan


def _doc(k, n=5):
    """A valid omniscan/1 document whose features depend on k."""
    return {"format": "omniscan/1", "meta": {"pose": {"x_mm": k, "y_mm": 0}},
            "features": [{"theta_deg": (37.0 * i + k) % 360, "r_mm": 800 + 100 * i + k, "g": (-1) ** i * 1.5,
                          "i_l": 0.1 * i, "i_r": -0.1 * k, "wc_deg": 5.0, "wm_deg": 0.5,
                          "wsl_deg": 3.0, "wsr_deg": 4.0} for i in range(n)]}


def _write(path, doc):
    path.write_text(json.dumps(doc))
    return str(path)


def test_put_many_is_all_or_nothing(tmp_path):
    with PlaceLibrary(tmp_path / "p.sqlite") as lib:
        lib.put("b", _doc(1))
        with pytest.raises(BadInput, match="'b' already exists"):
            lib.put_many([("a", _doc(2)), ("b", _doc(3)), ("c", _doc(4))])
        with pytest.raises(BadInput, match="'d' is given twice"):
            lib.put_many([("d", _doc(2)), ("d", _doc(3))])
        assert lib.names() == ["b"]  # nothing of either refused batch was stored
        assert lib.put_many([("a", _doc(2)), ("c", _doc(4))]) == 2
        names, cells = lib.first_stage()
        assert names == ["a", "b", "c"]
        # what is stored is computed from the scan as parse_scan reads it
        table = sg.feature_table(parse_scan(_doc(4)))
        assert cells[2] == sg.cells_blob(table)
        np.testing.assert_array_equal(lib.feature_tables(["c"])["c"], table)


def test_a_layout_1_library_is_upgraded_with_signatures(tmp_path):
    db = tmp_path / "old.sqlite"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE places (name TEXT PRIMARY KEY, created_s REAL NOT NULL, "
                "updated_s REAL NOT NULL, scan_json TEXT NOT NULL, note TEXT NOT NULL DEFAULT '')")
    con.execute("INSERT INTO places VALUES ('dock', 1.0, 2.0, ?, '')", (json.dumps(_doc(7)),))
    con.execute("PRAGMA user_version = 1")
    con.commit()
    con.close()
    with PlaceLibrary(db) as lib:
        names, cells = lib.first_stage()
        assert names == ["dock"] and cells == [sg.cells_blob(sg.feature_table(parse_scan(_doc(7))))]
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert con.execute("SELECT version FROM signatures").fetchall() == [(sg.VERSION,)]
    assert con.execute("SELECT COUNT(*) FROM place_features").fetchone() == (1,)
    con.close()


def test_a_signature_of_another_version_is_recomputed_not_compared(tmp_path):
    db = tmp_path / "p.sqlite"
    with PlaceLibrary(db) as lib:
        lib.put("dock", _doc(3))
    con = sqlite3.connect(db)
    con.execute("UPDATE signatures SET version = ?, cells = ?", (sg.VERSION + 1, b"\x00" * 8))
    con.commit()
    con.close()
    with PlaceLibrary(db) as lib:
        _names, cells = lib.first_stage()
    assert cells == [sg.cells_blob(sg.feature_table(parse_scan(_doc(3))))]


def test_record_scan_files_under_their_stems_all_or_nothing(tmp_path, capsys):
    db = str(tmp_path / "p.sqlite")
    a = _write(tmp_path / "kitchen.json", _doc(1))
    b = _write(tmp_path / "hall.json", _doc(2))
    bad = tmp_path / "broken.json"
    bad.write_text('{"format": "omniscan/1", "features": [{"theta_deg": 400}]}')
    assert main(["record", "--scan", a, str(bad), "--db", db]) == 2
    assert "broken.json" in capsys.readouterr().err
    assert main(["record", "--scan", a, b, "--db", db, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [p["place"] for p in out["places"]] == ["kitchen", "hall"]
    assert main(["record", "dock", "--scan", a, "--db", db]) == 0
    (tmp_path / "sub").mkdir()
    again = _write(tmp_path / "sub" / "kitchen.json", _doc(5))
    assert main(["record", "--scan", again, "--db", db]) == 2  # recorded already
    assert "already exists" in capsys.readouterr().err
    assert main(["record", "--scan", a, again, "--db", db, "--replace"]) == 2  # one stem twice
    assert "would both be stored as 'kitchen'" in capsys.readouterr().err
    assert main(["record", "x", "--scan", a, b, "--db", db]) == 2
    # a file is stored, or read, without a board: the board's options are refused, not ignored
    for cmd in (["record", "y", "--scan", a], ["locate", "--scan", a]):
        assert main(cmd + ["--db", db, "--port", "virtual"]) == 2
        assert "--port, --world and --pose are for scanning with a board" in capsys.readouterr().err
    with PlaceLibrary(db) as lib:
        assert lib.names() == ["dock", "hall", "kitchen"]


def test_places_lists_from_the_summaries_with_a_limit(tmp_path, capsys):
    db = tmp_path / "p.sqlite"
    with PlaceLibrary(db) as lib:
        lib.put_many([("p%03d" % k, _doc(k, n=1 + k % 4)) for k in range(150)])
    capsys.readouterr()
    assert main(["places", "--db", str(db)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1 + 100 + 1 and "150 places in all" in lines[-1]
    assert main(["places", "--db", str(db), "--json", "--limit", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["count"] == 150 and [p["name"] for p in out["places"]] == ["p000", "p001", "p002"]
    assert [p["features"] for p in out["places"]] == [1, 2, 3]
    with pytest.raises(SystemExit) as exit_:  # refused by the option parser, as every number is
        main(["places", "--db", str(db), "--limit", "-1"])
    assert exit_.value.code == 2 and "--limit: -1 is too small" in capsys.readouterr().err


@pytest.mark.parametrize("table, blob", [
    ("signatures", sg.cells(np.array([[1, 0, 0, 0]])).astype("<i4").tobytes() + b"\x7f\x7f\x7f\x7f"),
    ("signatures", b"\x00\x00\x00"),
    ("place_features", b"\x00" * 71),
    ("place_features", np.full(9, np.nan).astype("<f8").tobytes())])
def test_a_damaged_locating_row_is_refused_naming_the_place(tmp_path, capsys, table, blob):
    # another tool (or a damaged page) wrote a row that is not what the library stores: a cell id
    # beyond every cell (0x7f7f7f7f), a partial int32, a partial row of 9 float64s, NaNs
    db = tmp_path / "p.sqlite"
    scan = _write(tmp_path / "here.json", _doc(3))
    with PlaceLibrary(db) as lib:
        lib.put_many([("a", _doc(1)), ("b", _doc(3))])
    con = sqlite3.connect(db)
    con.execute("UPDATE %s SET %s = ? WHERE name = 'b'"
                % (table, "cells" if table == "signatures" else "features"), (blob,))
    con.commit()
    con.close()
    assert main(["locate", "--scan", scan, "--db", str(db)]) == 2
    err = capsys.readouterr().err
    assert "is corrupt: place 'b' is damaged" in err and "Traceback" not in err, err

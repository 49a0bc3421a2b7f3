"""Options as a user types them: negative numbers without ``=``, angles refused outside the range
the help gives, ``--rotation`` wherever a solve runs."""

import json

import pytest

from conftest import run_homing

from omnihoming import cli


def _parse(*argv):
    return cli.build_parser(argv[0]).parse_args(list(argv))


def test_negative_numbers_are_values_not_options():
    assert _parse("pose", "--set", "-5,-5").set == (-5, -5, None)
    assert _parse("record", "x", "--pose", "-5,-5,-90").pose == (-5, -5, 270.0)  # -90 ≡ 270 ccw
    assert _parse("board", "--pose", "-1e3,2e3").pose == (-1000, 2000, None)
    assert _parse("solve", "a", "b", "--rotation", "-30,2").rotation == (330.0, 2.0)
    assert _parse("where", "x", "--rotation", "-.5").rotation == (359.5, 0.0)


@pytest.mark.parametrize("argv, named", [
    (["go", "x", "--tolerance", "-5"], "--tolerance: -5 is too small"),  # a value, then refused
    (["solve", "a", "b", "--rotation", "-inf"], "--rotation: '-inf' is not a finite number"),
])
def test_a_negative_value_reaches_its_check(argv, named, capsys):
    with pytest.raises(SystemExit) as exit_:
        _parse(*argv)
    assert exit_.value.code == 2 and named in capsys.readouterr().err


def test_a_value_that_still_looks_like_an_option_is_told_to_use_equals(capsys):
    with pytest.raises(SystemExit):
        _parse("record", "x", "--note", "-hello")
    err = capsys.readouterr().err
    assert "argument --note: expected one argument" in err and "--note=VALUE" in err
    assert _parse("record", "x", "--note=-hello").note == "-hello"


@pytest.mark.parametrize("argv, said", [
    (["where", "dock", "--bogus"],
     "homing where: error: unrecognized arguments: --bogus (see 'homing where --help')"),
    (["go", "dock", "x", "y"],
     "homing go: error: unrecognized arguments: x y (see 'homing go --help')"),
    (["--bogus"], "homing: error: unrecognized arguments: --bogus (see 'homing --help')"),
])
def test_an_unknown_option_is_refused_by_the_command_it_was_given_to(argv, said, capsys):
    # argparse itself reports it from the top parser ("homing: error: ..."), which named
    # neither the command nor the help that lists its options
    with pytest.raises(SystemExit) as exit_:
        cli.build_parser(argv[0]).parse_args(argv)
    assert exit_.value.code == 2 and said in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("argv, said", [
    (["solve", "a", "b", "--rotation", "1e308"], "--rotation: 1e308 deg is too large: must be at most 360 deg"),
    (["solve", "a", "b", "--rotation", "-361"], "--rotation: -361 deg is too small: must be at least -360 deg"),
    (["pose", "--set", "2306,2098,1e308"], "--set: 1e308 deg is too large: must be at most 360 deg"),
    (["where", "x", "--pose", "1,2,nan"], "--pose: 'nan' is not a finite number"),
])
def test_angles_outside_the_range_the_help_gives_are_refused(argv, said, capsys):
    with pytest.raises(SystemExit) as exit_:
        _parse(*argv)
    assert exit_.value.code == 2 and said in capsys.readouterr().err
    # the range the message gives is the one the command's help states
    help_text = run_homing(argv[0], "--help").stdout
    assert "-360 to 360" in " ".join(help_text.split())


@pytest.mark.slow
def test_where_and_go_take_a_known_rotation(tmp_path):
    db = tmp_path / "lib.sqlite"
    env = {"HOMING_PORT": ""}
    out = run_homing("record", "dock", "--db", db, "--pose", "2600,2700,0", env=env)
    assert out.returncode == 0, out.stderr
    # 300 mm away, turned 90 deg: the estimate is about 90; told 0 (wrongly), the solve uses 0
    rot = {}
    for told in (None, "90", "0"):
        argv = ["where", "dock", "--db", db, "--pose", "2400,2500,90", "--json"]
        out = run_homing(*argv, *(["--rotation", told] if told else []), env=env)
        assert out.returncode == 0, out.stderr
        rot[told] = json.loads(out.stdout)["rotation_deg"]
    assert abs(rot[None] - 90.0) < 3.0 and rot["90"] == 90.0 and rot["0"] == 0.0
    out = run_homing("go", "dock", "--db", db, "--pose", "2400,2500,90", "--rotation", "0",
                     "--max-steps", "1", "--json", env=env)
    steps = json.loads(out.stdout)["steps"]
    assert steps[0]["rotation_deg"] == 0.0  # the first scan's solve was told the turn


@pytest.mark.slow
def test_every_subcommand_help_shows_examples_that_parse():
    import shlex

    assert set(cli.EXAMPLES) == set(cli.COMMANDS)
    for command, examples in cli.EXAMPLES.items():
        help_text = run_homing(command, "--help").stdout if command in ("go", "demo") else None
        if help_text is not None:  # two through the real entry point: the examples are printed
            assert all("$ " + e in help_text for e in examples), help_text
        for example in examples:
            argv = shlex.split(example)
            assert argv[0] == "homing" and argv[1] == command
            args = _parse(*argv[1:])  # argparse exits (a failure here) on an example it refuses
            assert args.command == command


def test_scan_and_demo_spell_their_output_alike():
    assert _parse("scan", "-o", "x.json").output == "x.json"
    assert _parse("scan", "--output", "x.json").output == "x.json"
    for spelling in ("-o", "--output", "--out"):  # --out: the demo's earlier spelling
        assert _parse("demo", spelling, "pics").out == "pics"


@pytest.mark.slow
def test_bench_refuses_quick_with_full_and_lists_its_sections():
    out = run_homing("bench", "--quick", "--full", timeout=60)
    assert out.returncode == 2 and "--quick and --full contradict" in out.stderr
    assert out.stdout == "" and "bench:" not in out.stderr  # refused before any work
    from omnihoming.bench import sections

    help_text = " ".join(run_homing("bench", "--help").stdout.split())
    names = [name for name, _module in sections()]
    assert len(names) >= 5 and "of: %s (default: all)" % ", ".join(names) in help_text


#: README spans that name a command in prose rather than show a command line to type.
README_MENTIONS = {"homing decode", "homing record --scan"}


def _readme_commands():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    return sorted({" ".join(span.split()) for span in re.findall(r"`(homing [^`]+)`", text)})


def test_every_command_the_readme_shows_in_its_text_parses_as_written():
    # (the code blocks are run as a script by test_product_readme.py; these are the commands in
    # the prose and the tables: a usage line's options must be its command's, a command line must
    # parse, placeholders such as NAME or FILE taken as values)
    import contextlib
    import io
    import re
    import shlex

    checked = 0
    for span in _readme_commands():
        argv = shlex.split(span)[1:]
        if span in README_MENTIONS or argv[0].startswith("-"):
            continue
        parser = cli.build_parser(argv[0])
        if "[" in span or "|" in span:  # a usage line
            sub = parser._subparsers._group_actions[0].choices[argv[0]]
            have = {o for a in sub._actions for o in a.option_strings}
            assert set(re.findall(r"--[a-z][a-z-]*", span)) <= have, span
        else:
            argv = ["x" if re.fullmatch(r"[A-Z][A-Z_]*", t) else t for t in argv]
            with contextlib.redirect_stderr(io.StringIO()) as err, \
                    contextlib.redirect_stdout(io.StringIO()):
                try:
                    parser.parse_args(argv)
                except SystemExit as exc:  # --help exits 0; a refused line exits 2
                    assert exc.code == 0, "%s: %s" % (span, err.getvalue())
        checked += 1
    assert checked >= 30  # the README's table and its walkthrough prose

"""The CLI's contract: help, exit statuses, no tracebacks."""

import pytest

from omnihoming.cli import COMMANDS, main

from conftest import run_homing


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "usage: homing" in capsys.readouterr().err


def test_every_contract_command_is_in_the_table():
    # docs/METHOD.md "CLI contract": outside scripts drive exactly these names.
    contract = {"board", "flash", "info", "scan", "solve", "record", "where", "go", "route",
                "pose", "decode", "bench", "demo"}
    assert contract <= set(COMMANDS)


@pytest.mark.slow
def test_unknown_option_is_exit_2_without_traceback():
    proc = run_homing("decode", "--no-such-option")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("argv", [["--version"]])
def test_version(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    assert "omnihoming" in capsys.readouterr().out

"""The RP2040 scanner board: drivers and the one wiring module (hw.py) built from board.json."""

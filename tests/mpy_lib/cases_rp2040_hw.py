"""The cases of tests/test_rp2040_hw.py: the RP2040 wiring built from board.json on the pin-level
fakes, the scan sequencer (made by ``main.make_service``) and the self-test running on it. Each
case returns what the test checks."""

import sys

import machine
import micropython
import rp2

import cases
import fakehw
from fakehw import FakeClock


class Board:
    """The wiring interface, as boards/rp2040/hw.py exports it (on the fake clock)."""


class Null:
    """The link's output: frames written nowhere."""

    def write(self, buf, off=0, n=None):
        return len(buf) - off if n is None else n


def _board(tt, line, sonar, clock, fw):
    b = Board()
    b.turntable, b.line, b.sonar, b.clock, b.pose, b.BOARD_KIND, b.FW_CONFIG = \
        tt, line, sonar, clock, None, 1, fw
    return b


def interface():
    from boards.rp2040 import hw
    import main

    cfg = main.settings(hw)          # every override is a name config.py knows
    tt = hw.turntable
    c = hw.clock
    t = c.ticks_us()
    c.sleep_us(10)
    return {
        "kind": hw.BOARD_KIND, "pose": hw.pose, "fw": hw.FW_CONFIG,
        "spr": tt.samples_per_rev, "msr": tt.motor_steps_per_rev, "step_us": tt.step_period_us,
        "index": tt.at_index(), "line": hw.line.read(), "cycle": hw.sonar.cycle_us(4000),
        "dt": c.ticks_diff(c.ticks_us(), t) >= 10,
        "sonar": type(hw.sonar).__name__, "line_kind": type(hw.line).__name__,
        "max_mm": cfg.SONAR_MAX_MM}


def boot():
    import main

    svc = main.boot("rp2040")
    sc = svc.scanner
    res = main._RESERVED
    return {"reserved": sc.intensity is res[0] and sc.ranges is res[1],
            "sizes": [len(res[0]), len(res[1])], "same_board": main.wiring("rp2040") is svc.hw,
            "kind": svc.board_kind, "detector": sc.detector is not None}


def maxbotix():
    from boards.rp2040 import builder

    cfg = builder.load_config()
    cfg["sonar"]["kind"] = "maxbotix_pw"
    clock = FakeClock()
    tt, line, sonar, fw = builder.build(cfg, clock=clock)
    chip = fakehw.MaxBotixPW(machine.PINS[cfg["pins"]["sonar_pw"]], clock,
                             machine.PINS[cfg["pins"]["sonar_rx"]])
    chip.pw_us = 147 * 40
    return {"kind": type(sonar).__name__, "mm": sonar.ping_mm(4000), "cycle": sonar.cycle_us(4000)}


def bad_board_json(edit):
    """``edit``: [section, key] to delete, or [section, key, value] to set."""
    from boards.rp2040 import builder

    cfg = builder.load_config()
    if len(edit) == 2:
        del cfg[edit[0]][edit[1]]
    else:
        cfg[edit[0]][edit[1]] = edit[2]
    try:
        builder.build(cfg)
        return {"err": None}
    except builder.BoardConfigError as e:
        return {"err": str(e)}


def index_irq():
    from boards.rp2040 import hw

    tt = hw.turntable
    pin = tt._index._pin            # the hall pin board.json names
    for i in range(7):
        tt.advance()
    pin.drive(0)                     # the magnet passes between two samples ...
    pin.drive(1)
    seen = tt.at_index()             # ... and is still reported once
    again = tt.at_index()
    idx = tt._index
    return {"seen": seen, "again": again, "edges": idx.edges,
            "edge_pos": idx.edge_position, "pos": tt._stepper.position, "hard": pin.hard}


def scan(lose, lock, temp):
    """A scan of 360 samples on the wiring: the mark 50 motor steps ahead, every ``lose``-th pulse
    lost, the revolution under ``heap_lock`` when ``lock``, board.json's air at ``temp`` °C."""
    from boards.rp2040 import builder
    import main
    import scanner

    cfg = builder.load_config()
    cfg["turntable"]["samples_per_rev"] = 360
    cfg["sonar"]["air_temp_c"] = temp
    clock = FakeClock()
    rp2.attach_clock(clock)          # one simulated time for the state machines, DMA and chip models
    tt, line, sonar, fw = builder.build(cfg, clock=clock)
    P = cfg["pins"]
    M = tt.motor_steps_per_rev
    magnet = fakehw.IndexMagnet(machine.PINS[P["step"]], machine.PINS[P["index"]], M, width=20,
                                at=M - 50, lose_every=lose)
    echo = fakehw.HCSR04(machine.PINS[P["sonar_trigger"]], machine.PINS[P["sonar_echo"]], clock)
    echo.echo_us = 5800

    class Scene(fakehw.TSL1401):
        # a bright panel over the second quarter turn after the mark (where the motor really is)
        def adc_raw(self, adc):
            p = (magnet.position - magnet.at) % M
            return 3000 if M // 4 <= p < M // 2 else 1000

    chip = Scene(machine.PINS[P["line_si"]], machine.PINS[P["line_clk"]], machine.ADCS[P["line_ao"]])
    # the service's scanner, polling a closed line (stdin: nothing comes), its frames nowhere
    s = main.make_service(_board(tt, line, sonar, clock, fw), sys.stdin.buffer, Null()).scanner
    out = {"check": s.check(0, 0, 0, 0)}
    s.prepare(1)
    st = tt._stepper
    sm = st._sm
    first_rise = sm.n_rises
    fault = None
    allocated = False
    if lock:
        micropython.heap_lock()      # the per-step loop, drivers and pin fakes included, allocates nothing
    try:
        s.acquire()
    except scanner.ScanFault as e:
        fault = e
    except MemoryError:
        allocated = True
    if lock:
        micropython.heap_unlock()
    out["fault"] = None if fault is None else [fault.code, fault.detail]
    out["allocated"] = allocated
    inten = s.intensity
    rises = [sm.rises[k] for k in range(first_rise, min(sm.n_rises, len(sm.rises)))]
    fig = s.figures()
    out.update({"lost": fig["lost_steps"], "pings": fig["pings"], "no_echo": fig["pings_no_echo"],
                "scan_us": fig["scan_us"], "tof_limit_ms": fig["tof_limit_ms"],
                "ranges": sorted(set(s.ranges)),
                "edges": [i for i in range(1, len(inten)) if inten[i] != inten[i - 1]],
                "levels": sorted(set(inten)), "violations": chip.violations, "gaps": st.gaps,
                "cruise": st.cruise_cycles, "periods": [b - a for a, b in zip(rises, rises[1:])],
                "line_waits": line.waits, "busy": sonar.busy, "ignored": echo.ignored,
                "min_ping_spacing": echo.min_spacing_us})
    return out


def selftest_checks(echo_us):
    """The self-test on the wiring (the mark 5 steps ahead, the line model at 1234 counts); the
    HC-SR04 model answering with an ``echo_us`` echo, none when None."""
    from boards.rp2040 import builder
    import selftest

    cfg = builder.load_config()
    clock = FakeClock()
    rp2.attach_clock(clock)
    tt, line, sonar, fw = builder.build(cfg, clock=clock)
    P = cfg["pins"]
    M = tt.motor_steps_per_rev
    magnet = fakehw.IndexMagnet(machine.PINS[P["step"]], machine.PINS[P["index"]], M, width=20, at=5)
    chip = fakehw.TSL1401(machine.PINS[P["line_si"]], machine.PINS[P["line_clk"]],
                          machine.ADCS[P["line_ao"]])
    for i in range(128):
        chip.pixels[i] = 1234
    if echo_us is not None:
        echo = fakehw.HCSR04(machine.PINS[P["sonar_trigger"]], machine.PINS[P["sonar_echo"]], clock)
        echo.echo_us = echo_us
    r = selftest.checks(_board(tt, line, sonar, clock, fw))
    r["enable_level"] = machine.PINS[P["enable"]].value()
    r["pulses"] = magnet.pulses
    return r


if __name__ == "__main__":
    cases.main(globals())

"""The cases of tests/test_rp2040_tsl1401.py: the TSL1401 driver against the pin-level model
(``fakehw.TSL1401``) and the PIO/DMA/ADC simulator on one fake clock. Each case returns what the
test checks."""

import machine
import micropython
import rp2
from machine import ADC, Pin

import cases
import fakehw
from fakehw import FakeClock
from boards.rp2040.tsl1401 import TSL1401


def make(n=16, exposure_us=2000):
    clock = FakeClock()
    rp2.attach_clock(clock)
    si = Pin(10, Pin.OUT)
    adc = ADC(Pin(26))
    s = TSL1401(4, si, 26, pixels_averaged=n, exposure_us=exposure_us, clock=clock)
    chip = fakehw.TSL1401(si, machine.PINS[11], adc)
    return chip, s, clock


def report(chip, s, values, clock=None):
    sm = s._sm
    si = [sm.bit_rises[0][k] for k in range(sm.n_bit_rises[0])]
    return {"values": values, "frames": chip.frames, "violations": chip.violations,
            "floating": chip.floating_reads, "reads": list(chip.reads_per_pixel),
            "si_gaps": [si[k + 1] - si[k] for k in range(len(si) - 1)]}


def first_frame():
    chip, s, clock = make(16)
    for i in range(128):
        chip.pixels[i] = 16 * i + 3  # distinct per pixel: the mean tells which were averaged
    t0 = clock.elapsed_us
    v = s.read()
    r = report(chip, s, [v])
    r["first_read_us"] = clock.elapsed_us - t0
    r["frame_us"] = s.frame_us()
    return r


def same_exposure():
    chip, s, clock = make(16, exposure_us=1500)
    a = s.read()
    clock.sleep_us(60000)  # a stall between two samples
    b = s.read()
    clock.sleep_us(2000)
    c = s.read()
    r = report(chip, s, [a, b, c])
    r["waits"] = s.waits
    return r


def timing():
    chip, s, clock = make(16)
    s.read()
    sm = s._sm
    clk = [sm.bit_rises[1][k] for k in range(sm.n_bit_rises[1])]
    clk_low = [sm.bit_falls[1][k] for k in range(sm.n_bit_falls[1])]
    si_hi = [sm.bit_rises[0][k] for k in range(sm.n_bit_rises[0])]
    si_lo = [sm.bit_falls[0][k] for k in range(sm.n_bit_falls[0])]
    pushes = [sm.pushes[k] for k in range(sm.n_pushes)]
    return {"clk": clk, "clk_low": clk_low, "si_hi": si_hi, "si_lo": si_lo,
            "pushes": pushes, "conversions": rp2.ADC.conversions}


def window(n):
    chip, s, clock = make(n)
    for i in range(128):
        chip.pixels[i] = 10 * i
    return {"v": s.read(), "first": s.first_pixel, "violations": chip.violations,
            "reads": list(chip.reads_per_pixel)}


def frames_read(frames):
    chip, s, clock = make(16)
    out = []
    for f in frames:
        for k in range(16):
            chip.pixels[56 + k] = f[k]
        out.append(s.read())
    return {"values": out}


def read_without_allocation():
    chip, s, clock = make(16)
    chip.pixels[64] = 2559

    def reads():
        t = 0
        for k in range(10):
            t += s.read()
        return t

    reads()
    ok = None
    micropython.heap_lock()
    try:
        reads()
        ok = True
    except MemoryError:
        ok = False
    micropython.heap_unlock()
    return {"ok": ok, "violations": chip.violations}


def viper_sum():
    from array import array
    from boards.rp2040 import tsl1401 as t

    sums = [[4095] * 126, list(range(16)), [0], [2048 + (k * 37) % 2000 for k in range(100)]]
    out = [t._sum16(array("H", c), len(c)) for c in sums] + [t._sum16(array("H", [7] * 10), 4)]
    return {"sums": out, "twin": hasattr(t, "_sum16_ref")}


def bad_pixels(n):
    try:
        make(n)
        return {"err": None}
    except ValueError as e:
        return {"err": str(e)}


def stuck_frame():
    chip, s, clock = make(16)
    for i in range(128):
        chip.pixels[i] = 1000
    s.read()
    s.read()                      # a frame is running
    s._sm.active(0)               # ... and stops: its DMA never finishes
    v0 = s.read()
    t = s.timeouts
    texts = getattr(s._sm, "text_execs", 0)
    v1 = s.read()
    v2 = s.read()
    return {"v": [v0, v1, v2], "timeouts": t, "texts": texts, "words": list(s._load_y),
            "encoded": [rp2.asm_pio_encode(i, 2) for i in ("pull()", "mov(y, osr)", "pull(noblock)")]}


if __name__ == "__main__":
    cases.main(globals())

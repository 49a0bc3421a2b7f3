"""``homing info [--port DEV] [--json]``: firmware and protocol version, board geometry, status."""

from omnihoming.commands import _common
from omnihoming.link.schema import Status


def add_arguments(p):
    _common.add_port(p)
    _common.add_virtual_start(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def describe(info):
    """The INFO fields plus derived units, as printed by ``--json``."""
    out = dict(info)
    out["intensity_step_deg"] = info["intensity_step_cdeg"] / 100.0
    out["range_step_deg"] = info["range_step_cdeg"] / 100.0
    out["scanning"] = bool(info["status"] & Status.SCANNING)
    out["has_scan"] = bool(info["status"] & Status.HAS_SCAN)
    return out


def run(args):
    import json

    with _common.board(args) as b:
        info = describe(b.device.info)
        info["port"] = b.port  # --port, $HOMING_PORT, the plugged board or a fresh one
    if args.json:
        print(json.dumps(info, sort_keys=True))
        return 0
    rows = [
        ("port", info["port"]),
        ("board", "%s, id %08x" % (info["board"], info["board_id"])),
        ("firmware", info["firmware"]),
        ("protocol", "version %d, fingerprint 0x%02x" % (info["proto_version"], info["fingerprint"])),
        ("turntable", "%d samples/rev (%.2f deg), %d motor steps/rev"
         % (info["samples_per_rev"], info["intensity_step_deg"], info["motor_steps_per_rev"])),
        ("sonar", "every %.2f deg, max %d mm" % (info["range_step_deg"], info["sonar_max_mm"])),
        ("features", "at most %d per scan; frames up to %d bytes" % (info["max_features"], info["max_frame"])),
        ("status", ("scanning" if info["scanning"] else "idle")
         + (", last scan %d" % info["last_scan_id"] if info["has_scan"]
            else ", holds no finished scan (none taken since it started, or the last one was "
                 "stopped)")),
    ]
    for key, value in rows:
        print("%-10s %s" % (key, value))
    return 0

"""``homing scan [--port DEV] -o FILE [--raw] [--json]``: one 360-degree scan into an omniscan/1 file.

The file holds the board's features; ``--raw`` adds the raw profiles (intensity and range samples),
fetched from the board after the scan. ``--json`` prints the board's scan statistics (SCAN_END)
on stdout. Progress goes to stderr.
"""


def add_arguments(p):
    p.add_argument("--port", metavar="DEV", help="the board's serial device (default: start a "
                   "fresh virtual board for this command)")
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="omniscan/1 file to write")
    p.add_argument("--raw", action="store_true", help="also store the raw intensity and range profiles")
    p.add_argument("--json", action="store_true", help="print the board's scan statistics as JSON")
    p.add_argument("--sonar-step", type=float, default=0.0, metavar="DEG",
                   help="sonar every DEG degrees (default: the board's, 1 degree)")


def statistics(result, info):
    """The scan's statistics from SCAN_END, with units in the names."""
    end = result["end"]
    return {
        "scan_id": result["scan_id"],
        "features": end["count"],
        "proc_us": end["proc_us"],
        "heap_peak_bytes": end["heap_peak"],
        "scan_ms": end["scan_ms"],
        "tof_limit_ms": end["tof_limit_ms"],
        "scan_over_tof": round(end["scan_ms"] / end["tof_limit_ms"], 4) if end["tof_limit_ms"] else None,
        "lost_steps": end["lost_steps"],
        "pings": end["pings"],
        "pings_no_echo": end["pings_no_echo"],
        "wire_bytes": result["wire_bytes"],
        "board": info["board"],
        "firmware": info["firmware"],
    }


def run(args):
    import json
    import sys

    from omnihoming.device import close_device, open_device
    from omnihoming.errors import BadInput
    from omnihoming.scanfile import Feature, Scan, save_scan

    sonar_step_ddeg = int(round(args.sonar_step * 10))
    # the board's rule (firmware/scanner.py check): whole tenths, >= 0.5 degree, dividing 360
    if args.sonar_step and (abs(sonar_step_ddeg - args.sonar_step * 10) > 1e-6
                            or not 5 <= sonar_step_ddeg <= 3600 or 3600 % sonar_step_ddeg):
        raise BadInput("--sonar-step %s: must be a whole number of tenths of a degree, at least "
                       "0.5, that divides 360 (e.g. 0.5, 1, 2, 5)" % args.sonar_step)
    dev, board = open_device(args.port)
    try:
        info = dev.info
        result = dev.scan(sonar_step_ddeg=sonar_step_ddeg)
        dev.info = dev.handshake()  # the geometry in force for this scan (range step)
        info = dev.info
        scan = Scan(features=[Feature.from_record(r) for r in result["records"]],
                    intensity_step_deg=info["intensity_step_cdeg"] / 100.0,
                    range_step_deg=info["range_step_cdeg"] / 100.0,
                    max_mm=info["sonar_max_mm"])
        if args.raw:
            n_i = 36000 // info["intensity_step_cdeg"]
            n_r = 36000 // info["range_step_cdeg"]
            scan.intensity = dev.raw(result["scan_id"], 0, n_i)
            scan.ranges_mm = dev.raw(result["scan_id"], 1, n_r)
        stats = statistics(result, info)
        meta = {"board": info["board"], "firmware": info["firmware"], "scan_id": result["scan_id"],
                "stats": stats}
        if info["board"] == "virtual":
            x_mm, y_mm = dev.pose()
            meta["pose"] = {"x_mm": x_mm, "y_mm": y_mm}
        scan.meta = meta
    finally:
        close_device(dev, board)
    save_scan(args.output, scan)
    if args.json:
        print(json.dumps(stats, sort_keys=True))
    else:
        print("homing: scan %d: %d features -> %s" % (result["scan_id"], len(scan.features),
                                                     args.output), file=sys.stderr)
    return 0

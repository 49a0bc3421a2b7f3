"""Taking a scan from a board as an omniscan/1 ``Scan``: what ``homing scan``, ``record``, ``where``
and ``go`` all do before anything else."""

from omnihoming.scanfile import Feature, Scan


def scan_statistics(result, info):
    """The scan's statistics from SCAN_END (and the session's repair counters), units in the names."""
    end = result["end"]
    stats = {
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
    if "link" in result:
        stats["link"] = result["link"]
    return stats


def take_scan(dev, raw=False, sonar_step_ddeg=0):
    """One scan on ``dev`` (a ``device.Device``): ``(Scan, statistics)``.

    The scan carries the board's features; with ``raw`` also its raw profiles. On a virtual board its
    meta carries the robot's true pose (``meta.pose``), so answers can be checked against the truth.
    """
    result = dev.scan(sonar_step_ddeg=sonar_step_ddeg)
    info = dev.info
    # The scan's own sonar step: one ping per range sample, evenly over the revolution (asking
    # INFO again would cost a round trip that a damaged line can lose).
    n_ranges = result["end"]["pings"] or 36000 // info["range_step_cdeg"]
    scan = Scan(features=[Feature.from_record(r) for r in result["records"]],
                intensity_step_deg=info["intensity_step_cdeg"] / 100.0,
                range_step_deg=360.0 / n_ranges,
                max_mm=info["sonar_max_mm"])
    if raw:
        scan.intensity = dev.raw(result["scan_id"], 0, 36000 // info["intensity_step_cdeg"])
        scan.ranges_mm = dev.raw(result["scan_id"], 1, n_ranges)
    stats = scan_statistics(result, info)
    meta = {"board": info["board"], "firmware": info["firmware"], "scan_id": result["scan_id"],
            "stats": stats}
    if info["board"] == "virtual":
        (x_mm, y_mm, heading_deg), _ = dev.pose()
        meta["pose"] = {"x_mm": x_mm, "y_mm": y_mm, "heading_deg": heading_deg}
    scan.meta = meta
    return scan, stats

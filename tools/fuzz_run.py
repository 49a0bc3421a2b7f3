"""Run the link fuzz harness (tools/fuzz_link.py) for a number of inputs and report.

    .venv/bin/python tools/fuzz_run.py --runs 1000000     # `make fuzz` (FUZZ_RUNS=...)
    .venv/bin/python tools/fuzz_run.py --runs 5000 --json # the bounded run inside `make test`

The corpus is seeded with every frame of protocol/vectors plus a few concatenations (so the
fuzzer starts from valid frames and mutates them) in a temporary directory; libFuzzer runs with
``-runs=N``. Prints the input count and the time (one JSON object with ``--json``); exit status 0
when all inputs ran without an escape, 1 otherwise (libFuzzer's crash report is shown).
"""

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HARNESS = REPO / "tools" / "fuzz_link.py"
VECTORS = REPO / "protocol" / "vectors"


def seed_corpus(directory):
    frames = []
    for path in sorted(VECTORS.glob("*.json")):
        for vec in json.loads(path.read_text()):
            frames.append(bytes.fromhex(vec["frame_hex"]))
    for i, frame in enumerate(frames):
        (directory / ("v%03d" % i)).write_bytes(frame)
    (directory / "all").write_bytes(b"".join(frames[:20]))
    (directory / "glued").write_bytes(b"\x13\x37" + frames[0] + frames[-1][:5] + frames[1])
    return len(frames) + 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1_000_000, help="inputs to run (default 1e6)")
    ap.add_argument("--max-len", type=int, default=512,
                    help="longest input in bytes (default 512: two frames and change)")
    ap.add_argument("--seed", type=int, default=1, help="libFuzzer seed (reproducible runs)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="omnihoming-fuzz-") as tmp:
        corpus = Path(tmp) / "corpus"
        corpus.mkdir()
        n_seeds = seed_corpus(corpus)
        cmd = [sys.executable, str(HARNESS), "-runs=%d" % args.runs,
               "-max_len=%d" % args.max_len, "-seed=%d" % args.seed, "-print_final_stats=1",
               "-artifact_prefix=%s/" % tmp, str(corpus)]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp)
        elapsed_s = time.perf_counter() - t0
    log = proc.stderr + proc.stdout
    m = re.search(r"Done (\d+) runs in (\d+) second", log)
    execs = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
    runs_done = int(execs.group(1)) if execs else (int(m.group(1)) if m else 0)
    ok = proc.returncode == 0 and m is not None
    report = {"harness": "tools/fuzz_link.py", "runs": runs_done, "requested": args.runs,
              "seeds": n_seeds, "time_s": round(elapsed_s, 1),
              "inputs_per_s": round(runs_done / elapsed_s) if elapsed_s else None,
              "ok": ok, "exit": proc.returncode}
    if args.json:
        print(json.dumps(report))
    else:
        print("fuzz: %d inputs in %.1f s (%s/s): %s" % (
            runs_done, elapsed_s, report["inputs_per_s"], "no escape" if ok else "FAILED"))
    if not ok:
        sys.stderr.write(log[-6000:])
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

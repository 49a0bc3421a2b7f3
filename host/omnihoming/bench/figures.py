"""The figures file: one ``homing bench`` run's report, and the docs' figures checked against it.

``homing bench --write-figures FILE`` (``make figures``: ``docs/figures.json``) writes the report of
the run with where and when it ran (``provenance``: the machine, its load, the date, the command).
A figure quoted in the docs or in a comment cites the key it comes from, right after the number::

    decodes 8.6 MB/s <!-- fig: link.decode_clean_MBps -->      (Markdown: invisible when rendered)
    # 8.6 MB/s of recorded stream (fig: link.decode_clean_MBps) (code: a comment or a docstring)

A key is the report's path, sections and keys joined by dots (a list's items by their index;
``provenance.wall_s``, ``provenance.load_average_before``: the run itself). The
number checked is the last one before the marker on its line, in the units the text uses: the
marker may scale the bench's value first (``/1024``: bytes quoted in KB; ``*100``: a fraction
quoted in per cent; ``*1000``, ``/1000``) and may say the quote is rounded coarser than its last
digit (``~1000``: 69,000×). The quote agrees when the value rounds to it at the quote's own
precision. ``check`` lists every quote that disagrees (or cites a key the file does not have);
``update`` rewrites every quote from the file at the precision it had, which is what
``make figures`` does after a bench run, so the docs follow one run.

Not a bench section (no ``SECTION``): ``homing bench`` lists only the modules that measure.
"""

import json
import os
import platform
import re
import sys
import tempfile
import time

#: ``fig: KEY [/x | *x] [~x]`` in an HTML comment or in parentheses; a KEY with spaces in "quotes".
MARKER = re.compile(r"(?:<!--\s*|\()fig:\s*(?:\"(?P<quoted>[^\"]+)\"|(?P<key>[A-Za-z0-9_.+%/\-]+))"
                    r"(?:\s*(?P<op>[*/])\s*(?P<factor>\d+(?:\.\d+)?))?"
                    r"(?:\s*~\s*(?P<step>\d+(?:\.\d+)?))?\s*(?:-->|\))")
#: A quoted number: 9,952 / 8.6 / 0.041 / −0.3 / 84K (a power of ten such as 1.4·10⁻⁸ is not one).
NUMBER = re.compile(r"(?<![\w.])[-−]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?![\d])")

#: The files whose figures are checked, relative to the repository, as glob patterns.
DOC_GLOBS = ("README.md", "docs/*.md", "protocol/*.md", "firmware/**/*.md", "firmware/**/*.py",
             "host/**/*.py", "tools/*.py", "tests/*.py", "tests/mpy_lib/*.py")
#: ... less the two that show the markers as examples (this module and its test).
NOT_DOCS = ("host/omnihoming/bench/figures.py", "tests/test_bench_figures.py")


class FigureError(Exception):
    """The figures file cannot be read, or a key names nothing in it."""


def provenance(argv, t0, load_before):
    """Where and when a bench run ran: the machine named, its load before and after."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            models = [line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")]
        if models:
            cpu = models[0]
    except OSError:
        pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count()
    return {"command": " ".join(["homing"] + list(argv)),
            "date": time.strftime("%Y-%m-%d %H:%M %Z", time.localtime(t0)),
            "machine": "%s, %s cores, %s %s" % (cpu, cores, platform.system(), platform.release()),
            "python": platform.python_version(),
            "load_average_before": round(load_before, 2),
            "load_average_after": round(os.getloadavg()[0], 2),
            "wall_s": round(time.time() - t0, 1)}


def write(path, report, prov):
    """The figures file at ``path``, replaced whole (a run that fails leaves the old one)."""
    doc = {"provenance": prov, "bench": report}
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".figures-", suffix=".json", dir=directory)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(doc, fh, indent=1, sort_keys=False)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def load(path):
    """The figures file's document (``provenance``, ``bench``)."""
    try:
        with open(path) as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as exc:
        raise FigureError("%s: cannot read the figures file: %s" % (path, exc)) from None
    if not isinstance(doc, dict) or not isinstance(doc.get("bench"), dict):
        raise FigureError("%s: not a figures file (no 'bench' report)" % path)
    return doc


def citable(doc):
    """What a marker may cite: the report's sections, and ``provenance.*`` (the run's load, its
    wall time)."""
    return dict(doc["bench"], provenance=doc.get("provenance", {}))


def lookup(report, key):
    """The number at ``key``: the keys of each level joined by dots, a list's items by their index
    (a key that holds a dot or a space itself is matched whole, the longest first)."""
    node, rest = report, key
    while rest:
        if isinstance(node, dict):
            found = [k for k in node if isinstance(k, str) and (rest == k or rest.startswith(k + "."))]
            if not found:
                raise FigureError("the figures file has no %r (nothing there for %r)" % (key, rest))
            part = max(found, key=len)
            node = node[part]
        elif isinstance(node, list):
            part = rest.split(".", 1)[0]
            if not (part.isdigit() and int(part) < len(node)):
                raise FigureError("the figures file has no %r (no item %r)" % (key, part))
            node = node[int(part)]
        else:
            raise FigureError("the figures file has no %r (%r is a value)" % (key, rest))
        rest = rest[len(part) + 1:]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise FigureError("the figures file's %r is not a number: %r" % (key, node))
    return node


class Quote:
    """One cited figure: where it is, the text of the number, and what the marker says."""

    def __init__(self, path, line, start, end, text, key, op, factor, step):
        self.path, self.line, self.start, self.end, self.text = path, line, start, end, text
        self.key, self.op, self.factor, self.step = key, op, factor, step

    @property
    def value(self):
        return float(self.text.replace(",", "").replace("−", "-"))

    @property
    def decimals(self):
        return len(self.text.split(".", 1)[1]) if "." in self.text else 0

    def expected(self, report):
        """The bench's value in the quote's units."""
        v = float(lookup(report, self.key))
        if self.op == "*":
            v *= self.factor
        elif self.op == "/":
            v /= self.factor
        return v

    def agrees(self, report):
        v = self.expected(report)
        half = 0.5 * (self.step if self.step else 10.0 ** -self.decimals)
        return abs(v - self.value) <= half * (1 + 1e-9) + 1e-12

    def formatted(self, report):
        """The bench's value written as this quote writes its number."""
        v = self.expected(report)
        if self.step:
            v = round(v / self.step) * self.step
        text = "%.*f" % (self.decimals, v)
        if text.lstrip("-").split(".")[0] == "0" and float(text) == 0:
            text = text.lstrip("-")
        if "," in self.text:
            whole, _, frac = text.partition(".")
            sign = "-" if whole.startswith("-") else ""
            whole = "{:,}".format(int(whole.lstrip("-")))
            text = sign + whole + ("." + frac if frac else "")
        if self.text.startswith("−"):
            text = text.replace("-", "−", 1)
        return text

    def where(self):
        return "%s:%d" % (self.path, self.line)


def quotes(text, path="<text>"):
    """Every cited figure in ``text``: the number before each marker on its line."""
    out = []
    for lineno, line in enumerate(text.splitlines(), 1):
        prev_end = 0
        for m in MARKER.finditer(line):
            before = line[prev_end:m.start()]
            numbers = list(NUMBER.finditer(before))
            if not numbers:
                out.append(Quote(path, lineno, -1, -1, "", m.group("key") or m.group("quoted"),
                                 None, None, None))
            else:
                n = numbers[-1]
                out.append(Quote(path, lineno, prev_end + n.start(), prev_end + n.end(), n.group(),
                                 m.group("key") or m.group("quoted"), m.group("op"),
                                 float(m.group("factor")) if m.group("factor") else None,
                                 float(m.group("step")) if m.group("step") else None))
            prev_end = m.end()
    return out


def problems(text, report, path="<text>"):
    """What disagrees with the figures file in ``text``, one line each (none: all agree)."""
    out = []
    for q in quotes(text, path):
        if not q.text:
            out.append("%s: marker fig: %s follows no number" % (q.where(), q.key))
            continue
        try:
            if not q.agrees(report):
                out.append("%s: %s quoted for %s, the figures file says %s"
                           % (q.where(), q.text, q.key, q.formatted(report)))
        except FigureError as exc:
            out.append("%s: %s" % (q.where(), exc))
    return out


def update(text, report, path="<text>"):
    """``text`` with every cited figure rewritten from the figures file (unknown keys left)."""
    lines = text.split("\n")
    for q in reversed(quotes(text, path)):
        if not q.text:
            continue
        try:
            new = q.formatted(report)
        except FigureError:
            continue
        line = lines[q.line - 1]
        lines[q.line - 1] = line[:q.start] + new + line[q.end:]
    return "\n".join(lines)


def doc_files(repo):
    """The files whose figures are checked (DOC_GLOBS), sorted, without the virtualenv's."""
    from pathlib import Path
    repo = Path(repo)
    found = set()
    for pattern in DOC_GLOBS:
        found.update(p for p in repo.glob(pattern) if p.is_file() and ".venv" not in p.parts)
    return sorted(p for p in found if p.relative_to(repo).as_posix() not in NOT_DOCS)


def main(argv=None):
    """``python -m omnihoming.bench.figures [--update] [--figures FILE] [REPO]``: check (or
    rewrite) every cited figure in the repository's docs and comments against the figures file."""
    import argparse
    from pathlib import Path
    p = argparse.ArgumentParser(prog="python -m omnihoming.bench.figures", description=main.__doc__)
    p.add_argument("repo", nargs="?", default=".", help="the repository (default: here)")
    p.add_argument("--figures", default=None, help="the figures file (default: REPO/docs/figures.json)")
    p.add_argument("--update", action="store_true",
                   help="rewrite every cited figure from the file instead of checking")
    args = p.parse_args(argv)
    repo = Path(args.repo)
    try:
        report = citable(load(args.figures or repo / "docs" / "figures.json"))
    except FigureError as exc:
        print("figures: %s" % exc, file=sys.stderr)
        return 2
    bad, changed, cited = [], [], 0
    for f in doc_files(repo):
        text = f.read_text()
        if "fig:" not in text:
            continue
        rel = str(f.relative_to(repo))
        cited += len(quotes(text, rel))
        if args.update:
            new = update(text, report, rel)
            if new != text:
                f.write_text(new)
                changed.append(rel)
        bad.extend(problems(f.read_text(), report, rel))
    for line in bad:
        print(line)
    if args.update:
        print("figures: %d cited figures, %d files rewritten%s" % (
            cited, len(changed), (": " + ", ".join(changed)) if changed else ""), file=sys.stderr)
    else:
        print("figures: %d cited figures, %d disagree" % (cited, len(bad)), file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

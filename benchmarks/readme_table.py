"""Write the README's performance table from the figures ``bench_figures.py`` saved (``make readme-bench``).

The table sits between two markers in README.md and is replaced whole, so
it is never edited by hand: ``make bench`` measures and saves the figures
(``out/bench/figures.json``), and this script writes them. ``parse`` reads
a table back; ``tests/test_readme.py`` checks that the README's table is
one this script wrote (its form, not its timings).

Usage: python benchmarks/readme_table.py [FIGURES_JSON] [--readme README.md]
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BEGIN = "<!-- bench:begin: written by benchmarks/readme_table.py from `make bench`'s figures; not by hand -->"
END = "<!-- bench:end -->"
HEADER = "| figure | engine | median | x `aba` | range of x `aba` | note |\n|---|---|---|---|---|---|"
_INTRO = (
    "Measured on {date} by `make bench` ({source}): each figure timed around the whole public call (a run's "
    "recording included), as a ratio to Pinocchio's own `aba` on the same rigid model called from Python in the "
    "same run; the median is per call, or per right-hand side for a whole run."
)
_ROW = re.compile(
    r"^\| (?P<name>[^|]+) \| (?P<engine>native|python) \| (?P<median>\d+\.\d\d) us \| (?P<ratio>\d+\.\d\d) \| "
    r"(?P<low>\d+\.\d\d)-(?P<high>\d+\.\d\d) \| (?P<note>[^|]*) \|$"
)
_DATE = re.compile(r"^Measured on (?P<date>\d{4}-\d\d-\d\d) by `make bench` \((?P<source>[^)]+)\)")


def render(record: dict) -> str:
    """The README block, markers included, of a saved record (``{"date", "source", "figures": [...]}``)."""
    rows = [
        f"| {f['name']} | {f['engine']} | {f['median']:.2f} us | {f['ratio']:.2f} | {f['low']:.2f}-{f['high']:.2f} "
        f"| {f['note']} |"
        for f in record["figures"]
    ]
    intro = _INTRO.format(date=record["date"], source=record.get("source", "benchmarks/bench_figures.py"))
    return "\n".join([BEGIN, intro, "", HEADER, *rows, END])


def block(text: str) -> str:
    """The block between the markers of a README's text, markers included.

    Raises:
        ValueError: no such block, or more than one.
    """
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"README.md must hold one performance block, from {BEGIN!r} to {END!r}")
    return text[text.index(BEGIN) : text.index(END) + len(END)]


def parse(table: str) -> dict:
    """The record a block was rendered from (the inverse of :func:`render`, to its printed digits).

    Raises:
        ValueError: a line that is not of the form :func:`render` writes.
    """
    lines = table.split("\n")
    if lines[0] != BEGIN or lines[-1] != END or lines[2] != "" or "\n".join(lines[3:5]) != HEADER:
        raise ValueError("the performance block does not have the markers, intro and header render() writes")
    date = _DATE.match(lines[1])
    if date is None:
        raise ValueError(f"the performance block's intro does not say when it was measured: {lines[1]!r}")
    figures = []
    for line in lines[5:-1]:
        row = _ROW.match(line)
        if row is None:
            raise ValueError(f"not a row render() writes: {line!r}")
        numbers = {key: float(row[key]) for key in ("median", "ratio", "low", "high")}
        figures.append({"name": row["name"], "engine": row["engine"], **numbers, "note": row["note"]})
    return {"date": date["date"], "source": date["source"], "figures": figures}


def write(readme: Path, record: dict) -> None:
    """Replace the performance block of ``readme`` by the one of ``record``."""
    text = readme.read_text(encoding="utf-8")
    readme.write_text(text.replace(block(text), render(record)), encoding="utf-8")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("figures", nargs="?", type=Path, default=REPO / "out" / "bench" / "figures.json")
    parser.add_argument("--readme", type=Path, default=REPO / "README.md")
    args = parser.parse_args(argv)
    if not args.figures.is_file():
        parser.error(f"{args.figures}: no such file; `make bench` measures and saves the figures first")
    write(args.readme, json.loads(args.figures.read_text(encoding="utf-8")))
    print(f"{args.readme}: performance table written from {args.figures}")


if __name__ == "__main__":
    main()

"""BEM estimates of every Bravo 7 link, cold: wall and CPU time (issue 19's budget, 10 s wall).

Each repeat runs in a fresh process with a fresh cache directory, so that
capytaine's import and every solve are paid, as on a user's first
``assemble(..., hydrodynamics="bem")``. The figure is the wall time of the
nine links' estimates (``estimate_link`` on each ``<link>`` of the arm, as
``assemble`` calls it; capytaine's import included), with the CPU time of
the process over the same span (all its threads).

Usage: python benchmarks/bench_bem.py [--repeats 3] [--panels 600]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

#: The budget of the issue (s, wall, cold, on this machine's two cores).
BUDGET = 10.0

_CHILD = """
import json, sys, time, xml.etree.ElementTree as ET
from uvms_pin.assembly import arm_description
from uvms_pin.hydrodynamics.geometry import estimate_link

panels = int(sys.argv[1])
text, source, package_dirs = arm_description("bravo7_no_ee")
links = ET.fromstring(text.encode()).findall("link")
wall, cpu = time.perf_counter(), time.process_time()
found = [estimate_link(link, 1028.0, source, package_dirs, panels=panels) for link in links]
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
solved = [e for e in found if e is not None]
print(json.dumps({"wall": wall, "cpu": cpu, "links": len(solved), "solves": sum(e.seconds for e in solved)}))
"""


def cold_run(panels: int) -> dict:
    """One cold estimate of the Bravo 7's links, in a fresh process with an empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        environment = {**os.environ, "UVMS_PIN_CACHE": cache}
        done = subprocess.run(
            [sys.executable, "-c", _CHILD, str(panels)], env=environment, capture_output=True, text=True, check=True
        )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--panels", type=int, default=None, help="the BEM's panels (default: bem.DEFAULT_PANELS)")
    args = parser.parse_args(argv)
    from uvms_pin.hydrodynamics.bem import DEFAULT_PANELS

    panels = args.panels or DEFAULT_PANELS
    runs = [cold_run(panels) for _ in range(args.repeats)]
    walls, cpus = [r["wall"] for r in runs], [r["cpu"] for r in runs]
    load = os.getloadavg()[0]
    print(
        f"Bravo 7, {runs[0]['links']} links, {panels} panels, cold: wall median {statistics.median(walls):.2f} s "
        f"(range {min(walls):.2f}-{max(walls):.2f}), CPU median {statistics.median(cpus):.2f} s "
        f"(range {min(cpus):.2f}-{max(cpus):.2f}); load average {load:.1f}; "
        f"budget {BUDGET:g} s wall: {'met' if statistics.median(walls) <= BUDGET else 'NOT met'}"
    )
    return runs


if __name__ == "__main__":
    main()

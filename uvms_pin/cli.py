"""The ``uvms-pin`` command line.

    uvms-pin run SCENARIO [--out DIR] [--duration T] [--no-figures] [--html FILE]
    uvms-pin view RESULT.npz [--scenario SCENARIO] [--speed S]
    uvms-pin info [URDF]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .errors import UvmsPinError

__all__ = ["main", "summary"]


def summary(scenario, result) -> str:
    """What a run did: entry times, final distance to each region, obstacles, V's largest increase."""
    controller = scenario.controller
    lines = [
        f"{scenario.name}: {scenario.description}",
        f"  simulated {result.t[-1]:g} s in {result.wall_time:.2f} s ({result.real_time_factor:.0f}x real time), "
        f"{result.n_rhs} right-hand-side evaluations",
        f"  {'region':<44}{'entered at':>12}{'final distance':>17}{'inside at end':>15}",
    ]
    obstacles = []
    for region_set, series in ((controller.secondary, result.eta), (controller.primary, result.p_e)):
        for region in region_set.regions:
            name = f"{region_set.point}:{region.name}"
            entered = result.entry_times.get(name, float("nan"))
            entered_text = "never" if np.isnan(entered) else f"{entered:.2f} s"
            if region.repulsive:
                inside = np.array([not region.contains(x) for x in series])
                depth = max(region.distance(x) for x in series)
                obstacles.append(
                    f"  {name:<44}{entered_text:>12}   inside for {inside.mean() * (result.t[-1] - result.t[0]):.1f} s, "
                    f"deepest {depth:.4f} m, {'clear' if region.contains(series[-1]) else 'INSIDE'} at the end"
                )
                continue
            final = region.distance(series[-1])
            unit = "rad" if region.uses_attitude else "m"
            inside = "yes" if region.contains(series[-1]) else "no"
            lines.append(f"  {name:<44}{entered_text:>12}{final:>13.3g} {unit:<3}{inside:>15}")
    if obstacles:
        lines.append(f"  {'keep-out region':<44}{'entered at':>12}")
        lines += obstacles
    rest = "never" if np.isnan(result.rest_time) else f"from {result.rest_time:.1f} s"
    final_speed = np.linalg.norm(result.zeta[-1])
    lines.append(f"  at rest (|zeta| < {scenario.options['rest_speed']:g}): {rest}; final |zeta| = {final_speed:.3g}")
    if final_speed < scenario.options["rest_speed"] and controller.rest_report(result.q[-1])["stalled"]:
        lines.append("  STALLED: the potentials' pulls cancel through J^T outside the regions (docs/paper_errata.md, erratum 4)")
    increase = float(np.max(np.diff(result.V))) if result.V.size > 1 else 0.0
    verdict = "V never increases" if increase <= 0 else "V increased"
    lines.append(f"  V: {result.V[0]:.6g} J -> {result.V[-1]:.3g} J; largest increase between samples {increase:.3g} J ({verdict})")
    return "\n".join(lines)


def _run(args) -> int:
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    result = scenario.run(duration=args.duration)
    out = Path(args.out or Path("out") / scenario.name)
    out.mkdir(parents=True, exist_ok=True)
    written = [result.save(out / "result.npz")]
    text = summary(scenario, result)
    (out / "summary.txt").write_text(text + "\n")
    written.append(out / "summary.txt")
    if not args.no_figures:
        import matplotlib

        matplotlib.use("Agg")
        from .plotting import save_figures

        written += save_figures(result, scenario.controller, out)
    if args.html:
        from .viz import export_html

        written.append(export_html(result, args.html, scenario=scenario))
    print(text)
    print("  written: " + ", ".join(str(path) for path in written))
    return 0


def _view(args) -> int:
    from .simulation import SimulationResult
    from .viz import view

    result = SimulationResult.load(args.result)
    scenario = None
    if args.scenario or result.metadata.get("source"):
        from .scenario import load_scenario

        scenario = load_scenario(args.scenario or result.metadata["source"])
    view(result, scenario=scenario, speed=args.speed, block=True)
    return 0


def _info(args) -> int:
    from .loader import load

    print(load(args.urdf).summary())
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="uvms-pin", description="Underwater vehicle-manipulator systems on Pinocchio")
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="simulate a scenario, write its result, summary and figures")
    run.add_argument("scenario", help="a scenario .toml file, or the name of a bundled one")
    run.add_argument("--out", help="output directory (default out/<scenario name>)")
    run.add_argument("--duration", type=float, help="simulated time (s), instead of the scenario's")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--html", help="also write a standalone HTML replay page of the run")
    run.set_defaults(handler=_run)
    view = commands.add_parser("view", help="play a saved result in a live meshcat viewer")
    view.add_argument("result", help="a result.npz written by 'uvms-pin run'")
    view.add_argument("--scenario", help="the scenario, to draw its regions (default: the one recorded)")
    view.add_argument("--speed", type=float, default=1.0, help="playback speed (default real time)")
    view.set_defaults(handler=_view)
    info = commands.add_parser("info", help="print a model's summary")
    info.add_argument("urdf", nargs="?", help="a URDF file (default: the bundled ODIN)")
    info.set_defaults(handler=_info)
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except UvmsPinError as exc:
        print(f"uvms-pin: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

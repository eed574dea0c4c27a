"""The ``uvms-pin`` command line.

    uvms-pin run SCENARIO [--out DIR] [--duration T] [--no-figures] [--html FILE] [--allow-xacro]
    uvms-pin view RESULT.npz [--speed S] [--host ADDRESS]
    uvms-pin info [URDF]
    uvms-pin hydro MODEL --out FILE [--replace] [--panels N]
    uvms-pin list
    uvms-pin sweep SPEC.toml [--out DIR] [--workers N | --scheduler ADDRESS] [--allow-xacro]
    uvms-pin plot-sweep DIR --x KEY [--y KEY] --metric COLUMN [--kind auto|heatmap|scatter] [--by case|KEY]
                        [--output FILE]
    uvms-pin --version

A result file describes itself (:mod:`uvms_pin.result`): ``view`` needs no
scenario.

At the terminal:

* every error ends as one line, ``uvms-pin: ErrorClass: message``, and a
  warning as ``uvms-pin: warning: message``; ``--debug`` (before or after
  the command) shows the traceback instead;
* arguments and output paths are checked before a run starts
  (:class:`~uvms_pin.errors.UsageError`); a mistyped command, scenario,
  model or allocator is told the closest name;
* ``run`` writes ``result.npz`` whole or not at all (a temporary file, then
  a rename), so a full disk leaves the old result, its summary and figures
  as they were, and says so in one line; a new result first removes the
  old summary, figures and page, so that those in ``--out`` always belong
  to the result beside them (the figures are only those the run has:
  :func:`uvms_pin.plotting.save_figures`); ``--html`` checks the page's
  meshes before the run, and may name a file in ``--out`` before it exists;
* ``run`` reports the wall time of the whole run, the integration's and the
  recording's apart;
* Ctrl-C during ``run`` saves what was simulated so far as a partial
  result (and its summary), says where in one line, and exits with 130;
* ``view`` stops its meshcat server on Ctrl-C, SIGTERM and SIGHUP alike, and the
  server stops by itself if ``view`` is killed; it listens on 127.0.0.1
  unless ``--host`` says otherwise (docs/architecture.md, "Trust");
* ``run`` and ``sweep`` refuse a xacro model file unless ``--allow-xacro``
  is given: expanding one runs the code it holds.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import warnings
from pathlib import Path

from .errors import UsageError, UvmsPinError
from .options import ENGINES

__all__ = ["main"]

#: Exit statuses: a typed error, another failure, an interruption (128 + SIGINT), a closed pipe (128 + SIGPIPE).
EXIT_ERROR, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_PIPE = 2, 1, 130, 141


def _positive(value, option: str, command: str) -> float | None:
    """A command-line number that must be > 0 (None stays None)."""
    from .validation import number

    return (
        None
        if value is None
        else number(value, field=option, source=f"uvms-pin {command}", error=UsageError, positive=True)
    )


def _run(args) -> int:
    from .report import summary
    from .scenario import load_scenario
    from .simulation import SimulationInterrupted
    from .validation import output_directory, output_file

    duration = _positive(args.duration, "--duration", "run")
    scenario = load_scenario(args.scenario, allow_xacro=args.allow_xacro)
    out = output_directory(
        Path("out") / scenario.name if args.out is None else args.out, field="--out", source="uvms-pin run", make=False
    )
    html = None if args.html is None else _page_path(args.html, out)
    if html is not None:
        from .viz.viewer import visual_model

        visual_model(scenario.robot)  # the page's meshes, checked before the run
    try:
        result, interrupted = scenario.run(duration=duration, engine=args.engine), False
    except SimulationInterrupted as stopped:
        result, interrupted = stopped.result, True
    output_directory(out, field="--out", source="uvms-pin run")
    if html is not None and not interrupted:  # its folder, inside --out, can be made now
        output_directory(html.parent, field="--html", source="uvms-pin run")
        html = output_file(html, field="--html", source="uvms-pin run")
    text = summary(result)
    written = _write_run(result, text, out, not (args.no_figures or interrupted), None if interrupted else html)
    if interrupted:
        meta = result.metadata
        print(
            f"uvms-pin: interrupted at t = {meta['interrupted_at']:.6g} s of {meta['t_final']:g} s; "
            f"the partial result is in {written[0]}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    print(text)
    print("  written: " + ", ".join(str(path) for path in written))
    return 0


def _page_path(html, out: Path) -> Path:
    """``--html``, checked before the run: a file that can be written, or one in a folder that making
    ``--out`` (after the run) makes or could hold: ``--out`` itself, a folder inside it, or one of its
    parents (``run paper_square --html out/square.html``, ``--out`` being ``out/paper_square``)."""
    from .validation import output_directory, output_file

    path = Path(html)
    folder, out = path.parent.absolute(), out.absolute()
    if not folder.exists() and (folder == out or out in folder.parents or folder in out.parents):
        output_directory(folder, field="--html", source="uvms-pin run", make=False)
        return path
    return output_file(html, field="--html", source="uvms-pin run")


def _write_run(result, text: str, out: Path, figures: bool, html: Path | None) -> list[Path]:
    """``result.npz``, its summary ``text``, figures and page, so that those in ``out`` always belong to
    the result beside them.

    The result is first written whole beside ``result.npz`` (:meth:`~uvms_pin.result.SimulationResult.save`);
    if that fails (a full disk), the old result and its files are as they were. Then the old summary,
    figures and page are removed, the new result renamed into place, and its files written. If one of
    those cannot be written, none is left, and the error says that the result is written.
    """
    from .plotting import FIGURES
    from .validation import replace_atomically, write_error

    path = out / "result.npz"
    try:
        written = [result.save(out / f".result.{os.getpid()}.tmp.npz")]
    except UsageError as exc:
        raise UsageError(
            f"the new result cannot be written there ({exc.reason}): {path} and the files beside it are as they were",
            source="uvms-pin run",
            field="--out",
            value=str(out),
        ) from None
    companions = [out / "summary.txt", *(out / name for name in FIGURES), *([html] if html else [])]
    for companion in companions:
        companion.unlink(missing_ok=True)
    os.replace(written[0], path)
    written[0] = path
    try:
        replace_atomically(out / "summary.txt", lambda file: file.write_text(text + "\n"))
        written.append(out / "summary.txt")
        if figures:
            written += _figures(result, out)
        if html is not None:
            from .viz import export_html

            written.append(export_html(result, html))
    except OSError as exc:
        for companion in companions:
            companion.unlink(missing_ok=True)
        raise UsageError(
            f"cannot be written: {write_error(exc)} ({exc.strerror}); {path} is written, and no summary, "
            "figure or page is left beside it",
            source="uvms-pin run",
            field="--out",
            value=str(out),
        ) from None
    return written


def _figures(result, out: Path) -> list[Path]:
    try:
        import matplotlib
    except ImportError as exc:
        raise ImportError("the figures need matplotlib: pip install 'uvms-pin[plot]' (or pass --no-figures)") from exc
    matplotlib.use("Agg")
    from .plotting import save_figures

    return save_figures(result, out)


def _view(args) -> int:
    from .result import SimulationResult
    from .viz import view

    speed = _positive(args.speed, "--speed", "view")
    view(SimulationResult.load(args.result), speed=speed, block=True, host=args.host)
    return 0


def _info(args) -> int:
    from .loader import load

    print((_scenario_robot(args.urdf) or load(args.urdf)).summary())
    return 0


def _scenario_robot(name):
    """The assembled robot of a scenario (a ``.toml`` file, or a bundled scenario's name), or None for a model."""
    from .resources import bundled_scenarios
    from .scenario import scenario_robot

    if name is None:
        return None
    path = Path(name)
    if path.suffix == ".toml" or (not path.exists() and path.parent == Path(".") and name in bundled_scenarios()):
        return scenario_robot(name, allow_xacro=True)  # info expands a xacro file it is given, as for a model
    return None


def _hydro(args) -> int:
    from .hydrodynamics import write_description
    from .hydrodynamics.bem import DEFAULT_PANELS, FEWEST_PANELS
    from .validation import integer

    panels = DEFAULT_PANELS if args.panels is None else args.panels
    panels = integer(panels, field="--panels", source="uvms-pin hydro", error=UsageError, minimum=FEWEST_PANELS)
    written, found = write_description(args.model, args.out, replace=args.replace, panels=panels)
    for name, estimate in found.items():
        body = estimate.body
        diagonal = " ".join(f"{v:.3g}" for v in body.added_mass.diagonal())
        print(f"  {name}: V = {body.volume:.4g} m^3, diag M_A = {diagonal} ({estimate.seconds:.2f} s of BEM)")
    print(f"{len(found)} links estimated; written: {written}")
    return 0


def _list(args) -> int:
    from .resources import bundled_models, bundled_scenarios
    from .scenario import scenario_document

    print("bundled scenarios (uvms-pin run NAME):")
    for name in bundled_scenarios():
        description = scenario_document(name)[1].get("scenario", {}).get("description", "")
        print(f"  {name:<28}{_shortened(str(description))}")
    print("bundled models (uvms-pin info NAME):")
    for name in bundled_models():
        print(f"  {name}")
    return 0


def _shortened(text: str, width: int = 90) -> str:
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 3] + "..."


def _sweep(args) -> int:
    from .study import sweep
    from .validation import output_directory

    out = output_directory(
        Path("out") / Path(args.spec).stem if args.out is None else args.out,
        field="--out",
        source="uvms-pin sweep",
        make=False,
    )
    try:
        table = sweep(
            args.spec,
            workers=args.workers,
            scheduler=args.scheduler,
            out=out,
            allow_xacro=args.allow_xacro,
            engine=args.engine,
        )
    except KeyboardInterrupt:
        print(
            f"uvms-pin: interrupted; the finished runs are in {out}, and the same command makes the others",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    failed = table[table["status"] != "ok"]
    print(f"{len(table)} runs: {len(table) - len(failed)} ok, {len(failed)} failed; written: {out / 'runs.parquet'}")
    for status, count in failed["status"].value_counts().items():
        print(f"  {count} x {status}")
    return 0


def _plot_sweep(args) -> int:
    from .study import save_sweep_plot

    written = save_sweep_plot(args.directory, args.x, args.metric, args.y, args.kind, args.output, args.by)
    print(f"written: {written}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse, with its usage errors as one line (and the closest command for a mistyped one)."""

    def error(self, message):
        wrong = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if wrong:
            from .validation import suggestion

            message += suggestion(wrong.group(1), re.findall(r"'([^']*)'", wrong.group(2)))
        print(f"uvms-pin: UsageError: {message} (uvms-pin --help lists the commands)", file=sys.stderr)
        sys.exit(EXIT_ERROR)


_ALLOW_XACRO = "build .xacro model files: expanding one runs the Python code it holds (trust it as a program)"
_ENGINE = "native (the default: the C++ loop where it covers the run) or python (the reference)"


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    debug = argparse.ArgumentParser(add_help=False)
    debug.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an error")
    parser = _Parser(
        prog="uvms-pin", description="Underwater vehicle-manipulator systems on Pinocchio", parents=[debug]
    )
    parser.add_argument("--version", action="version", version=f"uvms-pin {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name, handler, help):
        sub = commands.add_parser(name, help=help, parents=[debug])
        sub.set_defaults(handler=handler)
        return sub

    run = command("run", _run, "simulate a scenario, write its result, summary and figures")
    run.add_argument("scenario", help="a scenario .toml file, or the name of a bundled one (uvms-pin list)")
    run.add_argument("--out", help="output directory (default out/<scenario name>)")
    run.add_argument("--duration", type=float, help="simulated time (s, > 0), instead of the scenario's")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--html", help="also write a standalone HTML replay page of the run")
    run.add_argument("--allow-xacro", action="store_true", help=_ALLOW_XACRO)
    run.add_argument("--engine", choices=ENGINES, default="native", help=_ENGINE)
    view = command("view", _view, "play a saved result in a live meshcat viewer (Ctrl-C, SIGTERM or SIGHUP stops it)")
    view.add_argument("result", help="a result.npz written by 'uvms-pin run'")
    view.add_argument("--speed", type=float, default=1.0, help="playback speed (> 0; default real time)")
    view.add_argument(
        "--host",
        default="127.0.0.1",
        help="the address the web viewer listens on (default 127.0.0.1: this machine only); 0.0.0.0 lets every "
        "machine that reaches this one watch the run, without a password",
    )
    info = command("info", _info, "print a model's summary (a scenario's assembled one too)")
    info.add_argument(
        "urdf",
        nargs="?",
        help="a URDF file, a bundled model's name, or a scenario (a .toml file or a bundled name: its assembled "
        "model); default: the bundled ODIN",
    )
    hydro = command(
        "hydro", _hydro, "write a copy of a description with hydrodynamics estimated from its collision geometry"
    )
    hydro.add_argument("model", help="a URDF or xacro file, or a bundled model's name")
    hydro.add_argument("--out", required=True, help="the URDF file to write")
    hydro.add_argument("--replace", action="store_true", help="also replace the links' existing hydrodynamic blocks")
    hydro.add_argument("--panels", type=int, help="BEM panels of the finest of three meshes (default 600)")
    command("list", _list, "list the bundled scenarios and models")
    study = command("sweep", _sweep, "make the runs of a sweep spec on Dask, one row each in DIR/runs.parquet")
    study.add_argument("spec", help="a sweep spec .toml file (docs/studies.md)")
    study.add_argument(
        "--out", help="output directory (default out/<spec name>); a rerun into it makes only the missing runs"
    )
    where = study.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="worker processes of the local cluster (default: one per core)")
    where.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    study.add_argument("--allow-xacro", action="store_true", help=_ALLOW_XACRO)
    study.add_argument("--engine", choices=ENGINES, default="native", help=_ENGINE)
    plot = command(
        "plot-sweep", _plot_sweep, "draw a column of a sweep's table against its keys (a heatmap or a scatter)"
    )
    plot.add_argument("directory", help="a sweep's output directory (or its runs.parquet)")
    plot.add_argument("--x", required=True, help="a swept key, e.g. model.added_mass_scale or controller.damping[0]")
    plot.add_argument("--y", help="a second swept key (a heatmap for a grid, a scatter otherwise)")
    plot.add_argument(
        "--metric", required=True, help="the column to show, e.g. entry_time:vehicle:vehicle square, or ok"
    )
    plot.add_argument(
        "--kind", default="auto", choices=("auto", "heatmap", "scatter"), help="the kind of figure (default auto)"
    )
    plot.add_argument("--output", help="the PNG file (default DIR/<metric>_by_<x>[_<y>][_per_<by>].png)")
    plot.add_argument(
        "--by", help="separate the runs: 'case' (the spec's [cases]) or a column; a series or panel per group"
    )
    return parser


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings at the terminal: one line each."""
    print(f"uvms-pin: warning: {_one_line(message)}", file=sys.stderr)


def _silence_stdout():
    """Point stdout at /dev/null, so that the interpreter's last flush into a closed pipe says nothing."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if getattr(args, "debug", False):
        return args.handler(args)
    shown = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        return args.handler(args)
    except UvmsPinError as exc:
        print(f"uvms-pin: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_ERROR
    except ImportError as exc:
        print(f"uvms-pin: ImportError: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("uvms-pin: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (``uvms-pin list | head``): stop quietly, as a shell tool does
        _silence_stdout()
        return EXIT_PIPE
    except Exception as exc:  # noqa: BLE001 - the terminal gets one line; --debug gives the traceback
        print(
            f"uvms-pin: {type(exc).__name__}: {_one_line(exc)} (not an error uvms-pin expected: "
            "run again with --debug for the traceback, and report it)",
            file=sys.stderr,
        )
        return EXIT_FAILURE
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    sys.exit(main())

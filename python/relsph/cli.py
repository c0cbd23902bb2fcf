"""Command line: ``relsph run CONFIG.yaml [--set key=value ...] [--output FILE.h5] [--quiet]``,
``relsph check CONFIG.yaml``, ``relsph plot OUTPUT.h5 [--tau ...] [--field ...] [--out DIR]``,
``relsph generate --events N --out FILE.h5`` (built-in Glauber initial states),
``relsph ensemble CONFIG.yaml --events SPEC --out DIR`` and ``relsph ensemble-average DIR
--field F --tau T --out FILE`` (docs/ensembles.md),
``relsph export {iss,frzout,ccake,smash} RUN.h5 OUT [options]``,
``relsph convert-ccake CCAKE.yaml OUT.yaml [--allow-unmapped]`` (docs/ccake.md).

Exit status: 0 success; 2 bad configuration, initial conditions, input or output path;
1 failure during the run (engine error, write error); 128 + the signal number when interrupted
(130 SIGINT / Ctrl-C, 143 SIGTERM; the output is written with status ``interrupted``). Every error is one
line on stderr starting with ``relsph:`` -- never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_INPUT = 2
EXIT_INTERRUPTED = 130


def _version() -> str:
    from relsph import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="relsph",
        description="Relativistic SPH hydrodynamics: run one event from a YAML configuration.",
    )
    parser.add_argument("--version", action="version", version=f"relsph {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("config", metavar="CONFIG.yaml", help="run configuration (docs/config.md)")
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a configuration key, e.g. --set time.tau_end=3.0 or "
            "--set 'output.times=[1.5,2.0]' (VALUE is parsed as YAML; repeatable)",
        )

    run = sub.add_parser("run", help="run a simulation and write the HDF5 output")
    common(run)
    run.add_argument(
        "--output", "-o", metavar="FILE.h5", help="output file (overrides output.file)"
    )
    run.add_argument(
        "--force", action="store_true",
        help="write the output even if its name does not end in .h5 or .hdf5 (never over an input file)",
    )  # fmt: skip
    run.add_argument(
        "--quiet", "-q", action="store_true", help="no progress bar and no summary; errors and warnings only"
    )
    run.add_argument(
        "--log-level", choices=["debug", "info", "warning", "error"], default=None,
        help="log records shown on stderr (default warning) and written to --log-file (default info)",
    )  # fmt: skip
    run.add_argument("--log-file", metavar="FILE", help="write this run's log records to FILE (replaced)")
    run.add_argument(
        "--resume", action="store_true",
        help="continue from the checkpoint of output.checkpoint_every (OUTPUT.checkpoint.h5), bit for bit",
    )  # fmt: skip

    check = sub.add_parser(
        "check", help="validate a configuration and print it resolved (every default filled in)"
    )
    common(check)

    plot = sub.add_parser(
        "plot", help="draw maps and y = 0 profiles of an output file as PNG files (docs/gallery.md)"
    )
    plot.add_argument("output", metavar="OUTPUT.h5", help="a relsph output file")
    plot.add_argument(
        "--tau", type=float, nargs="+", metavar="TAU",
        help="snapshot times to draw (default: the first and the last snapshot)",
    )  # fmt: skip
    plot.add_argument(
        "--field", dest="fields", action="append", metavar="FIELD",
        help="field to draw: energy_density (default), temperature, entropy_density, pressure, "
        "ux, uy, ... (repeatable)",
    )  # fmt: skip
    plot.add_argument("--out", default=".", metavar="DIR", help="directory for the PNG files (created)")
    plot.add_argument(
        "--size", default="800x600", metavar="WxH", help="picture size in pixels (default 800x600)"
    )
    plot.add_argument(
        "--resolution", type=int, default=200, metavar="N", help="grid points per axis of a map"
    )
    plot.add_argument(
        "--compare", metavar="OTHER.h5",
        help="side-by-side maps of OUTPUT.h5 and OTHER.h5 (e.g. a source on and off): e, sqrt(pi:pi)/P "
        "and tau_pi sqrt(sigma:sigma) unless --field is given",
    )  # fmt: skip
    plot.add_argument("--extent", type=float, metavar="FM", help="--compare: half-width of the maps [fm]")

    gen = sub.add_parser(
        "generate", help="Monte-Carlo Glauber (TRENTo model) initial states into a TRENTo HDF5 file"
    )
    gen.add_argument("--events", "-n", type=int, required=True, metavar="N", help="number of events")
    gen.add_argument("--out", "-o", required=True, metavar="FILE.h5", help="output file (TRENTo's layout)")
    _generator_options(gen)

    ens = sub.add_parser("ensemble", help="run many events on dask.distributed (docs/ensembles.md)")
    common(ens)
    ens.add_argument(
        "--events", required=True, metavar="SPEC",
        help="FILE.h5[:a-b] (TRENTo HDF5), a folder of TRENTo text grids, CCAKE/ICCING files "
        "(comma-separated, patterns or @LIST), or generate:N (built-in generator)",
    )  # fmt: skip
    ens.add_argument("--out", required=True, metavar="DIR", help="folder of the event files and index.csv")
    ens.add_argument("--workers", type=int, default=2, metavar="N", help="LocalCluster worker processes (default 2)")
    ens.add_argument(
        "--threads-per-event", type=int, default=1, metavar="K", help="engine threads per event (default 1)"
    )
    ens.add_argument("--scheduler", metavar="ADDRESS", help="a running dask scheduler, e.g. tcp://host:8786")
    ens.add_argument("--force", action="store_true", help="use DIR even if it holds another configuration's events")
    ens.add_argument("--retries", type=int, default=1, metavar="R", help="reruns of a failed event (default 1)")
    ens.add_argument("--no-progress", action="store_true", help="no progress bar")
    _generator_options(ens)

    avg = sub.add_parser("ensemble-average", help="average a snapshot field over the events of an ensemble")
    avg.add_argument("dir", metavar="DIR", help="an ensemble folder (relsph ensemble --out)")
    avg.add_argument("--field", required=True, metavar="F", help="snapshot field, e.g. temperature, "
                     "inverse_reynolds_shear, knudsen_shear")  # fmt: skip
    avg.add_argument("--tau", type=float, required=True, metavar="T", help="snapshot time [fm/c]")
    avg.add_argument("--centrality", metavar="a-b", help="only the events in this class [%%]")
    avg.add_argument("--out", required=True, metavar="FILE", help=".h5, .npz (data) or .png (map)")
    avg.add_argument("--resolution", type=int, default=100, metavar="N", help="grid points per axis")
    avg.add_argument("--extent", type=float, metavar="FM", help="half-width of the grid [fm]")

    conv = sub.add_parser(
        "convert-ccake", help="translate a CCAKE YAML input file into a relsph configuration (docs/ccake.md)"
    )
    conv.add_argument("ccake", metavar="CCAKE.yaml", help="CCAKE's input parameter file")
    conv.add_argument("out", metavar="OUT.yaml", help="the relsph configuration to write")
    conv.add_argument(
        "--allow-unmapped", action="store_true",
        help="write OUT.yaml even if some CCAKE keys have no relsph equivalent (they are listed)",
    )  # fmt: skip

    export = sub.add_parser(
        "export", help="write a run's freeze-out surface for a particle sampler (docs/freezeout.md)"
    )
    export.add_argument("format", metavar="FORMAT", help="iss, frzout, ccake, smash or music-history")
    export.add_argument(
        "run", metavar="RUN.h5",
        help="a relsph output file with a freeze-out surface (music-history: with a history, output.history_every)",
    )  # fmt: skip
    export.add_argument(
        "out", metavar="OUT",
        help="iss, smash: a directory (created); frzout: a .npz file; ccake: a file (freeze_out.dat); "
        "music-history: a file (evolution_all_xyeta.dat)",
    )  # fmt: skip
    export.add_argument("--eos-to-use", type=int, metavar="N", help="iss: EOS_to_use (default: from the run's EoS)")
    export.add_argument("--template", metavar="FILE", help="iss: an iSS_parameters.dat whose lines are kept")
    export.add_argument(
        "--param", dest="params", action="append", default=[], metavar="KEY=VALUE",
        help="iss: set an iSS parameter, e.g. --param randomSeed=5 (repeatable)",
    )  # fmt: skip
    export.add_argument(
        "--layout", choices=("current", "bqssampler", "2025"), default="current",
        help="ccake: column layout (default current: '# B S Q' header + 40/45 columns)",
    )  # fmt: skip
    export.add_argument("--ymax", type=float, default=0.5, help="frzout, (2+1)D: rapidity half-width")
    export.add_argument("--ideal", action="store_true", help="frzout, music-history: leave out pi and Pi")
    export.add_argument(
        "--eta-max", type=float, default=None,
        help="smash, (2+1)D: |eta_s| range of the slices (default 0.5); music-history, (3+1)D: eta_s half-range "
        "of the grid (default: the particles' largest |eta_s|)",
    )  # fmt: skip
    export.add_argument("--dx", type=float, help="music-history: grid step in x and y [fm] (required)")
    export.add_argument("--dtau", type=float, help="music-history: time step of the grid [fm/c] (required)")
    export.add_argument("--deta", type=float, default=0.1, help="music-history, (3+1)D: eta_s step (default 0.1)")
    export.add_argument(
        "--x-max", type=float, help="music-history: grid half-width in x and y [fm] (default: the particles' largest |x|, |y|)"
    )
    export.add_argument(
        "--e-cut", type=float, default=0.0, help="music-history: leave out cells with e below this [GeV/fm^3] (default 0)"
    )
    export.add_argument("--events", type=int, default=100, help="smash: number_of_events in the sampler config")
    return parser


def _generator_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, metavar="S", help="base seed of the generator (default 0)")
    p.add_argument("--centrality", metavar="a-b", help="generator: only events in this class of total entropy [%%]")
    p.add_argument(
        "--calibration", type=int, default=2000, metavar="M",
        help="generator: minimum-bias events that fix the centrality cuts (default 2000)",
    )  # fmt: skip
    p.add_argument(
        "--generator", dest="generator", action="append", default=[], metavar="KEY=VALUE",
        help="generator parameter, e.g. cross_section=7.0, nucleon_width=0.5, fluctuation=1.0, "
        "reduced_thickness=0, normalisation=1, nucleon_min_dist=0, grid_max, grid_step (repeatable)",
    )  # fmt: skip


def _generate(args: argparse.Namespace) -> int:
    from relsph.ensemble import EnsembleError, parse_assignments, parse_range
    from relsph.ic.glauber import GlauberError, GlauberParameters, generate_events, write_events

    try:
        params = GlauberParameters.from_dict(parse_assignments(args.generator, "--generator"))
        centrality = parse_range(args.centrality, "--centrality") if args.centrality else None
        events, meta = generate_events(params, args.events, args.seed, centrality, args.calibration)
        write_events(args.out, events, params, meta)
    except (GlauberError, EnsembleError) as exc:
        return _fail(exc, EXIT_INPUT)
    print(f"relsph: {len(events)} events ({meta['trials']} trials) written to {args.out}")
    return EXIT_OK


def _ensemble(args: argparse.Namespace) -> int:
    from relsph.config import ConfigError
    from relsph.ensemble import EnsembleError, parse_assignments, parse_range, run_events
    from relsph.ic.glauber import GlauberError

    try:
        rows = run_events(
            args.config, args.events, out_dir=args.out, overrides=args.overrides, workers=args.workers,
            threads_per_event=args.threads_per_event, scheduler=args.scheduler, force=args.force,
            progress=False if args.no_progress else None, retries=args.retries,
            generator=parse_assignments(args.generator, "--generator"), seed=args.seed,
            centrality=parse_range(args.centrality, "--centrality") if args.centrality else None,
            calibration=args.calibration,
        )  # fmt: skip
    except (ConfigError, EnsembleError, GlauberError) as exc:
        return _fail(exc, EXIT_INPUT)
    except KeyboardInterrupt:
        return _fail("relsph: interrupted (finished events are in the index; rerun to resume)", EXIT_INTERRUPTED)
    failed = [r for r in rows if r.get("status") != "ok"]
    print(f"relsph: ensemble {len(rows) - len(failed)} ok, {len(failed)} failed; index {args.out}/index.csv")
    for r in failed:
        print(f"  event {r['event']}: {r.get('error', '')}", file=sys.stderr)
    return EXIT_RUN_FAILED if failed else EXIT_OK


def _ensemble_average(args: argparse.Namespace) -> int:
    from relsph.ensemble import EnsembleError, ensemble_average, parse_range, write_average

    try:
        centrality = parse_range(args.centrality, "--centrality") if args.centrality else None
        result = ensemble_average(args.dir, args.field, args.tau, centrality, args.resolution, args.extent)
        path = write_average(result, args.out)
    except EnsembleError as exc:
        return _fail(exc, EXIT_INPUT)
    print(f"relsph: <{args.field}> at tau = {args.tau:g} over {len(result['events'])} events: {path}")
    return EXIT_OK


def _export(args: argparse.Namespace) -> int:
    from relsph.freezeout import FreezeoutError, export_run

    fmt = args.format
    options: dict = {}
    if fmt == "iss":
        params = {}
        for item in args.params:
            key, eq, value = item.partition("=")
            if not eq or not key.strip():
                return _fail(f"relsph: export: --param must be KEY=VALUE, got {item!r}", EXIT_INPUT)
            params[key.strip()] = value.strip()
        options = {"eos_to_use": args.eos_to_use, "template": args.template, "parameters": params}
    elif fmt == "frzout":
        options = {"ymax": args.ymax, "viscous": not args.ideal}
    elif fmt == "ccake":
        options = {"layout": args.layout}
    elif fmt == "smash":
        options = {"eta_max": 0.5 if args.eta_max is None else args.eta_max, "number_of_events": args.events}
    elif fmt == "music-history":
        return _export_music_history(args)
    try:
        paths, messages = export_run(fmt, args.run, args.out, **options)
    except FreezeoutError as exc:
        return _fail(exc, EXIT_INPUT)
    except OSError as exc:
        return _fail(f"relsph: export: {exc.strerror or exc}: {exc.filename}", EXIT_INPUT)
    for message in messages:
        text = message if message.startswith("relsph:") else "relsph: " + message
        print(text.replace("relsph: ", "relsph: warning: ", 1), file=sys.stderr)
    for path in paths.values():
        print(path)
    return EXIT_OK


def _convert_ccake(args: argparse.Namespace) -> int:
    from relsph.convert_ccake import CcakeTranslationError, convert_ccake

    try:
        translation, written = convert_ccake(args.ccake, args.out, allow_unmapped=args.allow_unmapped)
    except CcakeTranslationError as exc:
        return _fail(f"relsph: convert-ccake: {exc}", EXIT_INPUT)
    except OSError as exc:
        return _fail(f"relsph: convert-ccake: {exc.strerror or exc}: {exc.filename}", EXIT_INPUT)
    for line in translation.report():
        print(line, file=sys.stderr)
    if written is None:
        n = len(translation.unmapped)
        return _fail(
            f"relsph: convert-ccake: {n} CCAKE key{'s' if n != 1 else ''} cannot be translated "
            f"(listed above); {args.out} not written (--allow-unmapped writes it without them)",
            EXIT_INPUT,
        )
    print(written)
    return EXIT_OK


def _export_music_history(args: argparse.Namespace) -> int:
    from relsph.analysis import HistoryError, write_music_history

    for flag, value in (("--dx", args.dx), ("--dtau", args.dtau)):
        if value is None:
            return _fail(f"relsph: export: music-history needs {flag}", EXIT_INPUT)
    try:
        header = write_music_history(
            args.run, args.out, dx=args.dx, dtau=args.dtau, deta=args.deta, x_max=args.x_max,
            eta_max=args.eta_max, e_cut=args.e_cut, viscous=not args.ideal,
        )  # fmt: skip
    except HistoryError as exc:
        return _fail(exc, EXIT_INPUT)
    except OSError as exc:
        return _fail(f"relsph: export: {exc.strerror or exc}: {exc.filename}", EXIT_INPUT)
    print(args.out)
    print(
        f"relsph: export: {header['cells']} cells over {header['ntau']} times "
        f"({int(header['nx'])} x {int(header['ny'])} x {int(header['neta'])} grid)",
        file=sys.stderr,
    )
    return EXIT_OK


def _plot(args: argparse.Namespace) -> int:
    from relsph.output import OutputError
    from relsph.plot import PlotError, plot_output

    try:
        width, _, height = args.size.lower().partition("x")
        size = (int(width), int(height))
    except ValueError:
        message = f"relsph: plot: --size must be WIDTHxHEIGHT in pixels, got {args.size!r}"
        return _fail(message, EXIT_INPUT)
    fields = [f for item in (args.fields or []) for f in item.split(",") if f]
    try:
        if args.compare:
            from relsph.plot import plot_comparison

            written, _ = plot_comparison(
                args.output, args.compare, args.tau, fields or None, args.out,
                size if args.size != "800x600" else (1200, 500), args.resolution, args.extent,
            )  # fmt: skip
        else:
            written = plot_output(args.output, args.tau, fields or None, args.out, size, args.resolution)
    except (OutputError, PlotError) as exc:
        return _fail(exc, EXIT_INPUT)
    for path in written:
        print(path)
    return EXIT_OK


def _check_facts(cfg: object) -> str:
    """``relsph check``: the particle count and the memory estimate, as YAML comments (warnings
    on stderr); a run that cannot fit is the error of :func:`relsph.run.preflight`."""
    from relsph import resources
    from relsph.run import preflight

    facts, warnings = preflight(cfg)  # type: ignore[arg-type]
    note = "lattice points before any energy cutoff"
    if facts["particles"] is None:
        from relsph.ic import build_initial_conditions

        facts, warnings = preflight(cfg, int(build_initial_conditions(cfg).n_particles))  # type: ignore[arg-type]
        note = "read from the initial-conditions file"
    for message in warnings:
        print(message, file=sys.stderr)
    have = facts.get("available")
    return (
        f"# particles: {facts['particles']} ({note})\n"
        f"# memory estimate: {resources.format_bytes(facts['memory'])} "
        f"({facts['bytes_per_particle']:.0f} bytes per particle, docs/performance.md; "
        f"available {resources.format_bytes(have) if have is not None else 'unknown'})\n"
    )


def _fail(message: object, code: int) -> int:
    from relsph.errors import one_line

    text = one_line(message, "relsph: ") if str(message).strip() else "relsph: error"
    print(text, file=sys.stderr)
    return code


def _tolerant_streams() -> None:
    """Print what the terminal's encoding cannot show as escapes (σ* -> \\u03c3*) instead of
    failing: the summary, the warnings and the errors carry units and symbols in UTF-8, and a
    terminal in a Latin-1, ASCII or C locale would otherwise end a finished run in a traceback."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")


def main(argv: Optional[Sequence[str]] = None) -> int:
    _tolerant_streams()
    args = build_parser().parse_args(argv)
    if args.command == "plot":
        return _plot(args)
    if args.command == "generate":
        return _generate(args)
    if args.command == "ensemble":
        return _ensemble(args)
    if args.command == "ensemble-average":
        return _ensemble_average(args)
    if args.command == "export":
        return _export(args)
    if args.command == "convert-ccake":
        return _convert_ccake(args)

    from relsph.logs import configured

    log_file = getattr(args, "log_file", None)
    block = configured(getattr(args, "log_level", None), log_file)
    try:
        block.__enter__()
    except OSError as exc:
        return _fail(f"relsph: --log-file: cannot write {log_file}: {exc.strerror or exc}", EXIT_INPUT)
    try:
        return _run_or_check(args)
    finally:
        block.__exit__(None, None, None)


def _run_or_check(args: argparse.Namespace) -> int:
    from relsph.config import ConfigError, load_config
    from relsph.ic import InitialConditionError
    from relsph.output import OutputError
    from relsph.run import RunError, RunInterrupted, format_summary, run_simulation

    try:
        cfg = load_config(args.config, args.overrides)
        if args.command == "check":
            facts = _check_facts(cfg)  # a run that cannot fit is an error before any output
            sys.stdout.write(cfg.resolved_yaml() + facts)
            return EXIT_OK
        result = run_simulation(
            cfg, output=args.output, progress=False if args.quiet else None,
            force=args.force, config_path=args.config, resume=args.resume,
        )  # fmt: skip
    except (ConfigError, InitialConditionError, OutputError) as exc:
        return _fail(exc, EXIT_INPUT)
    except RunError as exc:
        return _fail(exc, EXIT_RUN_FAILED)
    except OSError as exc:
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        return _fail(f"{exc.strerror or exc}{where}", EXIT_INPUT)
    except RunInterrupted as exc:
        return _fail(exc, exc.exit_code)
    except KeyboardInterrupt:
        return _fail("relsph: interrupted", EXIT_INTERRUPTED)
    if not args.quiet:
        print(format_summary(result))
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

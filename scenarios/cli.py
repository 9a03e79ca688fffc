"""The ``testbed`` command line: run a scenario, write a scene, run a benchmark.

    testbed babble --quick --seed 0 --out runs/b.rrd --json runs/b.json
    testbed identify --quick --json runs/id.json
    testbed scene identify --xml identify.xml
    testbed bench sim --json runs/s.json
    testbed list
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import sys
import time
import warnings
from pathlib import Path

from common.atomic import check_output_dir, check_output_path, remove_stale_temporaries
from common.errors import ConfigError, OutputError, TestbedError
from common.keyvalue import split_assignment
from sim.recorder import Recorder
from sim.scenes import SCENE_ALIASES, SCENES, build_scene
from sim.scenes.keyboard import format_task_figures, task_figures

from .base import (
    RunContext,
    apply_config_overrides,
    check_config,
    describe_config,
    format_table,
    merge_config,
    write_json_atomic,
)
from .limits import output_files
from .parallel import MAX_WORKERS, check_workers
from .registry import BENCHMARKS, SCENARIOS, get_benchmark, get_scenario
from .reproduce import __doc__ as reproduce_doc
from .reproduce import add_arguments as _reproduce_arguments
from .reproduce import run_cli as run_reproduce
from .sweep import add_arguments as _sweep_arguments
from .sweep import run_cli

log = logging.getLogger("testbed")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are :class:`ConfigError`: the CLI prints them as its one line."""

    def error(self, message: str):  # argparse's own prints the usage and exits
        where = self.prog.removeprefix("testbed").strip()
        raise ConfigError(f"{where}: {message}" if where else message)


def _workers(text: str) -> int:
    """``--workers``: a whole number from 1 to :data:`scenarios.parallel.MAX_WORKERS`."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number (1 to {MAX_WORKERS})") from None
    try:
        return check_workers(value, "--workers")
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--workers: ")) from None


def _add_common(parser: argparse.ArgumentParser, name: str) -> None:
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice of the run (default 0)")
    parser.add_argument("--data-seed", type=int, default=0,
                        help="seed of the datasets collected or read (default 0); apart from --seed, so a new "
                             "run seed reuses the data on disk")
    parser.add_argument("--quick", action="store_true", help="small size that runs in seconds (used by CI)")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"rerun recording to write (default runs/{name}-SEED.rrd)")
    parser.add_argument("--no-record", action="store_true", help="do not write a recording")
    parser.add_argument("--spawn", action="store_true", help="also stream the run to a rerun viewer")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help="write the results as JSON")
    parser.add_argument("--data-dir", type=Path, default=Path("data"),
                        help="where datasets are kept (default ./data)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a configuration value, e.g. --set duration_s=20 (repeatable)")
    parser.add_argument("--stream", action="append", default=[], metavar="STREAM.FIELD=VALUE",
                        help="override a sensor stream, e.g. --stream wrench.noise_std=0.05 (repeatable)")
    parser.add_argument("--show-config", action="store_true",
                        help="print the configuration with each value's type and allowed values, and exit")
    parser.add_argument("--no-progress", action="store_true", help="hide progress bars")
    parser.add_argument("--workers", type=_workers, default=1, metavar="N",
                        help="processes for independent fits, episodes or learners, 1 to 64 (same results as 1)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="testbed", description="MuJoCo testbed with online learners for multimodal robot sensing.",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log more")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, description) in SCENARIOS.items():
        p = sub.add_parser(name, help=description, description=description)
        _add_common(p, name)
        p.set_defaults(scenario=name)
    p = sub.add_parser("scene", help="write a compiled scene as MJCF (open it with python -m mujoco.viewer)")
    p.add_argument("name", help="scene name (see `testbed list`)")
    p.add_argument("--xml", type=Path, default=None, help="output MJCF path (without it the scene is built, its "
                   "figures printed, nothing written)")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene randomisation")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene option override")
    p = sub.add_parser("bench", help="speed benchmarks as ratios to a baseline measured in the same run")
    p.add_argument("what", choices=list(BENCHMARKS), help="; ".join(f"{k}: {v[1]}" for k, v in BENCHMARKS.items()))
    p.add_argument("--quick", action="store_true", help="shorter measurement")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=None, metavar="PATH", help="write the results as JSON")

    _sweep_arguments(sub.add_parser("sweep", help="a scenario over seeds (and a grid) as Ray tasks, mean +- std"))
    _reproduce_arguments(sub.add_parser(
        "reproduce", help="every headline claim of the four papers over seeds: one scorecard (REPORT.md)",
        description=reproduce_doc.split("\n\n")[0]))
    sub.add_parser("list", help="list scenarios, scenes and benchmarks")
    return parser


def _scenario_parser_with_extras(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    # Scenario modules may add flags of their own; import only the module that is asked for.
    if argv and argv[0] in SCENARIOS:
        module = get_scenario(argv[0])
        if hasattr(module, "add_arguments"):
            sub_action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
            module.add_arguments(sub_action.choices[argv[0]])
    return parser.parse_args(argv)


def _check_seed(name: str, value: int) -> None:
    if value < 0:
        raise ConfigError(f"{name} {value}: a seed must be a whole number >= 0")


def _viewer_on_path() -> None:
    """Make the ``rerun`` viewer that belongs to this interpreter findable by ``spawn``.

    The viewer is installed next to the interpreter (``.venv/bin/rerun``); a shell in which the
    virtual environment was not activated does not have that folder on ``PATH``.
    """
    here = Path(sys.executable).parent
    if (here / "rerun").exists() or (here / "rerun.exe").exists():
        os.environ["PATH"] = str(here) + os.pathsep + os.environ.get("PATH", "")
    elif shutil.which("rerun") is None:
        raise ConfigError(f"--spawn: no rerun viewer next to {sys.executable} nor on PATH; install rerun-sdk "
                          f"in this environment, or leave out --spawn and open the recording later")


def _check_outputs(paths: list[tuple[str, Path]], folders: list[tuple[str, Path]] = ()) -> None:
    """Every output can be written (checked before the run), no two outputs are the same file and no
    output file is one of the ``folders`` the run writes into (the data directory)."""
    seen: dict[Path, str] = {}
    for what, path in paths:
        check_output_path(path, what)
        key = path.resolve()
        if key in seen:
            raise OutputError(f"{what} and {seen[key]} are the same file {path}; give them different paths")
        seen[key] = what
    for what, folder in folders:
        key = Path(folder).resolve()
        if key in seen:
            raise OutputError(f"{seen[key]} {folder} is also the {what} folder; give them different paths")
    for _, path in paths:
        for tmp in remove_stale_temporaries(path):
            log.info("removed %s, left by an interrupted write", tmp)


def _run_scenario(args: argparse.Namespace) -> int:
    _check_seed("--seed", args.seed)
    _check_seed("--data-seed", args.data_seed)
    module = get_scenario(args.scenario)
    defaults = module.default_config()
    config = defaults
    if args.quick:
        config = merge_config(config, module.quick_config())
    if hasattr(module, "config_from_args"):
        config = module.config_from_args(config, args)
    config = apply_config_overrides(config, args.set, scenario=args.scenario)
    if args.stream:
        if "stream_overrides" not in config:
            raise ConfigError(f"testbed {args.scenario}: this scenario has no sensor streams to override")
        config["stream_overrides"] = list(config["stream_overrides"]) + list(args.stream)
    check_config(config, defaults, scenario=args.scenario)
    if args.show_config:
        print(describe_config(config, scenario=args.scenario))
        return 0
    out = None if args.no_record else (args.out or Path("runs") / f"{args.scenario}-{args.seed}.rrd")
    outputs = [("--out", out)] if out is not None else []
    if args.json:
        outputs.append(("--json", args.json))
    outputs += output_files(args.scenario, config)
    folders = [("--data-dir", Path(args.data_dir))] + ([("--dir", Path(config["dir"]))] if config.get("dir") else [])
    _check_outputs(outputs, folders)
    for what, folder in folders:
        check_output_dir(folder, what)
    if args.spawn:
        _viewer_on_path()
    started = time.perf_counter()
    with Recorder(out, app_id=f"testbed_{args.scenario}", spawn=args.spawn) as recorder:
        ctx = RunContext(seed=args.seed, recorder=recorder, data_dir=args.data_dir, data_seed=args.data_seed,
                         show_progress=not args.no_progress, workers=args.workers)
        results = module.run(config, ctx)
    wall_s = time.perf_counter() - started
    results.setdefault("scenario", args.scenario)
    results["seed"] = args.seed
    results["quick"] = bool(args.quick)
    results["config"] = config
    results["wall_time_s"] = wall_s
    if out is not None:
        results["recording"] = str(out)
    table = results.get("table")
    if table:
        print(format_table(table))
    for extra in results.get("extra_tables", []):
        print()
        print(format_table(extra))
    for note in results.get("notes", []):
        print(f"note: {note}")
    if out is not None:
        print(f"recording: {out}  (view it with: rerun {out})")
    if args.json:
        write_json_atomic(args.json, results)
        print(f"results: {args.json}")
    print(f"done in {wall_s:.1f} s")
    return 0


def _write_scene(args: argparse.Namespace) -> int:
    import numpy as np


    _check_seed("--seed", args.seed)
    if args.xml is not None:
        check_output_path(args.xml, "--xml")
    overrides: dict = {}
    for text in args.set:
        parts, raw = split_assignment(text, what="--set", form="KEY=VALUE", error=ConfigError)
        key = ".".join(parts)
        try:
            overrides[key] = json.loads(raw)
        except json.JSONDecodeError:
            overrides[key] = raw

    scene = build_scene(args.name, np.random.default_rng(args.seed), **overrides)
    if args.name == "keyboard":
        print(format_task_figures(task_figures(scene)))
    if args.xml is None:
        return 0
    args.xml.parent.mkdir(parents=True, exist_ok=True)
    scene.write_xml(args.xml)
    print(f"wrote {args.xml} ({scene.model.nbody} bodies, {scene.model.nu} actuators); "
          f"view it with: python -m mujoco.viewer --mjcf={args.xml}")
    return 0


def _run_bench(args: argparse.Namespace) -> int:
    module = get_benchmark(args.what)
    if args.json:
        _check_outputs([("--json", args.json)])
    results = module.run_bench(seed=args.seed, quick=args.quick)
    for table in [results.get("table")] + list(results.get("extra_tables", [])):
        if table:
            print(format_table(table))
            print()
    for note in results.get("notes", []):
        print(f"note: {note}")
    if args.json:
        write_json_atomic(args.json, results)
        print(f"results: {args.json}")
    return 0


def _list() -> int:
    print("scenarios:")
    for name, (_, description) in SCENARIOS.items():
        print(f"  {name:10s} {description}")
    print("scenes (testbed scene NAME):")
    for name, (_, description) in SCENES.items():
        print(f"  {name:10s} {description}")
    for old, new in SCENE_ALIASES.items():
        print(f"  {old:10s} the former name of {new}, still accepted (kept for one release)")
    print("benchmarks (testbed bench NAME):")
    for name, (_, description) in BENCHMARKS.items():
        print(f"  {name:10s} {description}")
    print("over seeds:")
    print(f"  {'sweep':10s} a scenario over seeds and a grid as Ray tasks: mean +- std of every figure")
    print(f"  {'reproduce':10s} every headline claim of the four papers over seeds: one scorecard (REPORT.md)")
    return 0


def _message(exc: BaseException) -> str:
    """One line for the terminal: a KeyError's message without the quotes ``str`` adds."""
    text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
    text = " ".join(str(text).split())
    return text or type(exc).__name__


def _warning_to_log(message, category, filename, lineno, file=None, line=None) -> None:
    """``warnings.showwarning`` for the command line: one line through the ``testbed`` logger (no source line)."""
    text = " ".join(str(message).split())
    if category is UserWarning or category.__name__.endswith("UserWarning"):
        log.warning("%s", text)
    else:
        log.warning("%s: %s", category.__name__, text)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 done, 2 a user error, 130 interrupted).

    Warnings raised by the library (``warnings.warn``) are shown as one logged line while it runs.
    """
    shown = warnings.showwarning
    warnings.showwarning = _warning_to_log
    try:
        return _main(argv)
    except KeyboardInterrupt:
        # the recorder and every atomic write drop their temporaries when the interrupt unwinds them
        print("testbed: interrupted", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = shown


def _main(argv: list[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv:
        parser.print_help()
        return 2
    try:
        args = _scenario_parser_with_extras(parser, argv)
    except TestbedError as exc:
        print(f"testbed: error: {_message(exc)}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        if args.command == "scene":
            return _write_scene(args)
        if args.command == "bench":
            return _run_bench(args)
        if args.command == "list":
            return _list()
        if args.command == "sweep":
            return run_cli(args)
        if args.command == "reproduce":
            return run_reproduce(args)
        if args.command is None:
            parser.print_help()
            return 2
        return _run_scenario(args)
    except (TestbedError, KeyError, ValueError, OSError) as exc:
        # OSError: a file that vanished or a disk that filled up mid-run; everything else the
        # testbed raises on purpose is a TestbedError (or one of the builtins it derives from)
        if args.verbose:
            log.exception("details")
        print(f"testbed: error: {_message(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

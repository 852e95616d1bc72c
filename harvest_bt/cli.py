"""``harvest-bt``: run, snapshot, validate, show, trace, campaign and benchmark missions.

Exit codes: 0 success, 1 mission failure or unfinished, 2 invalid input (each problem printed as
``FILE:LINE:COL: message``), 3 run-time fault (one line of explanation).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import sys
from typing import Any

from harvest_bt.errors import ConfigError, HarvestBTError, Location, Problem, RuntimeFault

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_FAULT = 0, 1, 2, 3


def _episode_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("tree", help="a tree file, or the name of a packaged tree (strawberry)")
    parser.add_argument("--robot", help="robot profile name or file (default: the tree's 'robot')")
    parser.add_argument("--scenario", help="scenario name or file (default: the tree's 'scenario')")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override a mission parameter, or scenario.KEY for the scenario")
    parser.add_argument("--max-ticks", type=int, default=None, help="stop after N ticks (UNFINISHED)")
    parser.add_argument("--tick-hz", type=float, default=None, help="ticks per second (default: profile, 25)")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON line")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="harvest-bt", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks of faults")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a mission")
    _episode_args(run)
    run.add_argument("--seed", type=int, default=0, help="fixes every random choice (default 0)")
    run.add_argument("--trace", help="write the tick trace to this JSON-lines file")
    run.add_argument("--gui", action="store_true", help="open the pybullet GUI (needs a display), paced to real time")
    run.add_argument("--record", metavar="FILE", help="render the episode off-screen to FILE.mp4 or FILE.gif")
    run.add_argument("--record-camera", metavar="NAME", default=None,
                     help="view (default), side, top, far, hand or a camera capability of the profile")
    run.add_argument("--record-fps", metavar="N", type=float, default=None,
                     help="frames per second of simulated time (default 10; taken every round(tick_hz / N) ticks)")

    snapshot = sub.add_parser("snapshot", help="render the initial scene of a scenario to a PNG")
    snapshot.add_argument("--scenario", required=True, help="scenario name or file")
    snapshot.add_argument("--out", required=True, help="the PNG file to write")
    snapshot.add_argument("--robot", help="a simulated robot profile to stand in the scene (default: no robot)")
    snapshot.add_argument("--camera", default="view", help="view (default), side, top, far, or with --robot hand")
    snapshot.add_argument("--seed", type=int, default=0)
    snapshot.add_argument("--set", dest="sets", action="append", default=[], metavar="scenario.KEY=VALUE")

    validate = sub.add_parser("validate", help="check tree files without running them")
    validate.add_argument("files", nargs="+")
    validate.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")

    show = sub.add_parser("show", help="print a tree")
    show.add_argument("tree")
    show.add_argument("--format", default="unicode", choices=("ascii", "unicode", "dot", "mermaid"))

    trace = sub.add_parser("trace", help="print a trace file readably")
    trace.add_argument("file")
    trace.add_argument("--node", help="only node paths matching this glob (e.g. '*/grasp*')")

    campaign = sub.add_parser("campaign", help="run seeded episodes in parallel and summarise them")
    _episode_args(campaign)
    campaign.add_argument("--episodes", type=int, required=True)
    campaign.add_argument("--workers", type=int, default=1)
    campaign.add_argument("--seed-start", type=int, default=0)
    campaign.add_argument("--out", help="folder for episodes.csv and summary.json")

    leaves = sub.add_parser("leaves", help="list every registered leaf")
    leaves.add_argument("--json", action="store_true")

    sub.add_parser("schema", help="print the JSON Schema of tree files")

    bench = sub.add_parser("bench", help="run a benchmark")
    bench.add_argument("name", help="ticks, ...")
    bench.add_argument("--json", action="store_true")
    bench.add_argument("--quick", action="store_true", help="a small run, to check the benchmark works")
    return parser


def _episode_config(args: argparse.Namespace, **extra: Any):
    from harvest_bt.episode import EpisodeConfig
    from harvest_bt.runtime import DEFAULT_MAX_TICKS

    return EpisodeConfig(tree=args.tree, robot=args.robot, scenario=args.scenario, sets=tuple(args.sets),
                         max_ticks=args.max_ticks or DEFAULT_MAX_TICKS, tick_hz=args.tick_hz, **extra)


def cmd_run(args: argparse.Namespace) -> int:
    from harvest_bt.episode import run_episode

    config = _episode_config(args, seed=args.seed, trace=args.trace, gui=args.gui, **_record_options(args))
    result, _ = run_episode(config)
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{result.status} after {result.ticks} ticks ({result.sim_time_s:.2f} s on the clock, "
              f"{result.wall_s:.2f} s of wall time)")
        if config.record:
            print(f"  recorded: {config.record} ({config.record_camera} camera)")
        for key, value in summary.items():
            if key not in ("status", "ticks", "sim_time_s", "wall_s"):
                print(f"  {key}: {value}")
    if result.status == "FAULT":
        print(f"harvest-bt: fault: {result.reason}; the robot was stopped safely", file=sys.stderr)
        return EXIT_FAULT
    return EXIT_OK if result.status == "SUCCESS" else EXIT_FAILED


def _record_options(args: argparse.Namespace) -> dict[str, Any]:
    """EpisodeConfig's record fields from ``--record``, ``--record-camera`` and ``--record-fps``."""
    from harvest_bt.record import DEFAULT_CAMERA, DEFAULT_FPS

    if args.record is None:
        given = [name for name, value in (("--record-camera", args.record_camera), ("--record-fps", args.record_fps))
                 if value is not None]
        if given:
            raise ConfigError([Problem(Location(name), "needs --record FILE") for name in given])
        return {}
    return {"record": args.record, "record_camera": args.record_camera or DEFAULT_CAMERA,
            "record_fps": DEFAULT_FPS if args.record_fps is None else args.record_fps}


def cmd_snapshot(args: argparse.Namespace) -> int:
    from harvest_bt.snapshot import snapshot

    width, height = snapshot(args.scenario, args.out, args.robot, args.camera, args.seed, tuple(args.sets))
    print(f"{args.out}: {width} x {height}, {args.camera} camera")
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from harvest_bt.episode import EpisodeConfig, prepare

    problems = []
    for file in args.files:
        try:
            prepare(EpisodeConfig(tree=file, sets=tuple(args.sets)))
            print(f"{file}: ok")
        except ConfigError as exc:
            problems += exc.problems
    if problems:
        raise ConfigError(problems)
    return EXIT_OK


def cmd_show(args: argparse.Namespace) -> int:
    from harvest_bt.display import show
    from harvest_bt.episode import resolve_tree
    from harvest_bt.loader import load_mission

    print(show(load_mission(resolve_tree(args.tree)), args.format))
    return EXIT_OK


def cmd_trace(args: argparse.Namespace) -> int:
    from harvest_bt.display import format_trace
    from harvest_bt.trace import read_trace

    try:
        records = read_trace(args.file)
    except OSError as exc:
        raise HarvestBTError(f"{args.file}: cannot read trace: {exc.strerror}") from None
    for line in format_trace(records, args.node):
        print(line)
    return EXIT_OK


def cmd_campaign(args: argparse.Namespace) -> int:
    from harvest_bt.campaign import run_campaign

    summary = run_campaign(_episode_config(args), args.episodes, args.workers, args.seed_start, args.out)
    if args.json:
        print(json.dumps(summary))
    else:
        lo, hi = summary["ci95"]
        print(f"{summary['episodes']} episodes: success rate {summary['success_rate']:.1%} "
              f"(95 % interval {lo:.1%}-{hi:.1%}), {summary['wall_s']:.1f} s")
        for name, stats in summary["metrics"].items():
            print(f"  {name}: mean {stats['mean']:g}, median {stats['median']:g}, p95 {stats['p95']:g}, "
                  f"sum {stats['sum']:g}")
        for reason, count in summary["failures"].items():
            print(f"  failure x{count}: {reason}")
    return EXIT_OK


def _leaf_rows() -> list[dict[str, Any]]:
    from harvest_bt.registry import REGISTRY
    from harvest_bt.typecheck import field_types, required_fields, type_name

    rows = []
    for spec in REGISTRY.specs():
        required = required_fields(spec.params)
        params = []
        for field in dataclasses.fields(spec.params):
            default = None if field.name in required else (
                field.default if field.default is not dataclasses.MISSING else field.default_factory())
            params.append({"name": field.name, "type": type_name(field_types(spec.params)[field.name]),
                           "required": field.name in required, "default": default})
        ports = [{"name": p.name, "direction": p.direction, "type": type_name(p.type),
                  "required": p.required, "description": p.description} for p in spec.ports.values()]
        rows.append({"name": spec.name, "summary": spec.summary, "origin": spec.origin,
                     "requires": list(spec.requires), "params": params, "ports": ports})
    return rows


def cmd_leaves(args: argparse.Namespace) -> int:
    rows = _leaf_rows()
    if args.json:
        print(json.dumps(rows, default=str))
        return EXIT_OK
    for row in rows:
        needs = f"  (needs {', '.join(row['requires'])})" if row["requires"] else ""
        print(f"{row['name']}: {row['summary']}{needs}")
        for p in row["params"]:
            default = "required" if p["required"] else f"default {p['default']!r}"
            print(f"    {p['name']}: {p['type']}, {default}")
        for p in row["ports"]:
            print(f"    {p['name']}: {p['direction']} port, {p['type']}{'' if p['required'] else ', optional'}"
                  f": {p['description']}")
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    from harvest_bt.schema import tree_schema

    print(json.dumps(tree_schema(), indent=2, default=str))
    return EXIT_OK


def cmd_bench(args: argparse.Namespace) -> int:
    from harvest_bt.bench import BENCHMARKS

    if args.name not in BENCHMARKS:
        raise HarvestBTError(f"unknown benchmark '{args.name}' (available: {', '.join(sorted(BENCHMARKS))})")
    result = importlib.import_module(BENCHMARKS[args.name]).run(quick=args.quick)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
    return EXIT_OK


COMMANDS = {"run": cmd_run, "snapshot": cmd_snapshot, "validate": cmd_validate, "show": cmd_show, "trace": cmd_trace,
            "campaign": cmd_campaign, "leaves": cmd_leaves, "schema": cmd_schema, "bench": cmd_bench}


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except ConfigError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return EXIT_INVALID
    except RuntimeFault as exc:
        if args.debug:
            raise
        print(f"harvest-bt: fault: {exc}", file=sys.stderr)
        return EXIT_FAULT
    except HarvestBTError as exc:
        if args.debug:
            raise
        print(f"harvest-bt: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except BrokenPipeError:  # the reader of our output went away (| head)
        sys.stderr.close()
        return EXIT_OK
    except KeyboardInterrupt:
        print("harvest-bt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

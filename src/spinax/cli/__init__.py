"""The ``spinax`` command (also ``python -m spinax``).

Subcommands: ``demo`` (tumbling bodies, the intermediate-axis flip, charts and an accuracy
table), ``simulate`` (a TOML/JSON scene file or a built-in scene to NPZ/CSV), ``lecture`` (the
lecture's worked examples computed with spinax), ``bench`` (``spinax.bench``) and ``fit``
(``_fit``, its options in ``_fit_args``). Each subcommand's module is imported only when it
runs, so ``--help`` stays fast.
"""

import argparse
import sys

_DESCRIPTION = """\
spinax: batched, accurate, differentiable rigid-body rotation in JAX.

commands:
  demo              integrate a batch of tumbling bodies (with the intermediate-axis flip)
                    against the exact solution; write charts and an accuracy table
  simulate SCENE    run a scene file (.toml/.json) or a built-in scene; write NPZ/CSV
                    (and extended XYZ, VTK)
  lecture           print the lecture's worked examples, computed with spinax
  bench ...         speed and accuracy benchmarks (spinax bench --help)
  fit FILE ...      fit inertia (and a torque) to a trajectory file (spinax fit --help)

Conventions: q = q^GB scalar first (q0, q1, q2, q3), Hamilton product; ω is the body-frame ω^B.
Run 'spinax COMMAND --help' for a command's options.

Compiled programs are kept in JAX's persistent cache ($XDG_CACHE_HOME/spinax/jax, default
~/.cache/spinax/jax), so a later run compiles less; 'spinax --no-cache COMMAND' or
SPINAX_NO_CACHE=1 turns it off (bench never uses it: it measures compilation).
"""

_DELEGATED = {"bench": ("spinax.bench", "main")}  # commands that parse their own options


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spinax",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        usage="spinax [-h] [--version] [--no-cache] {demo,simulate,lecture,bench,fit} ...",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"spinax {__version__}")
    parser.add_argument(
        "--no-cache", action="store_true", help="do not use the persistent compilation cache"
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", title=argparse.SUPPRESS)

    demo = commands.add_parser(
        "demo",
        prog="spinax demo",
        help="the demo: tumbling bodies vs the exact solution",
        description="Integrate a batch of tumbling bodies (spins near each principal axis, "
        "including the unstable intermediate axis that flips) with three solvers, compare "
        "them with the exact solution, print an accuracy table and write charts.",
    )
    demo.add_argument(
        "--out", default="spinax-demo", help="output directory (default ./spinax-demo)"
    )

    simulate = commands.add_parser(
        "simulate",
        prog="spinax simulate",
        help="run a scene file or a built-in scene",
        description="Integrate a scene and save the trajectory. SCENE is a .toml or .json "
        "file (tables inertia, torque, initial, time, solver, output; see 'spinax simulate "
        "--example') or the name of a built-in scene ('spinax simulate --list'). Outputs a "
        "scene file names must lie in its directory or the working directory; the options "
        "below write anywhere. A run past the work limits is refused without --force; a long "
        "run shows its progress on stderr.",
    )
    simulate.add_argument(
        "scene",
        nargs="?",
        metavar="SCENE_OR_FILE",
        help="a .toml/.json scene file or a built-in name",
    )
    simulate.add_argument(
        "--out", metavar="FILE", help="trajectory file (.npz or .csv); overrides output.path"
    )
    simulate.add_argument(
        "--extxyz", metavar="FILE", help="also write extended XYZ for OVITO (.xyz or .extxyz)"
    )
    simulate.add_argument(
        "--vtk", metavar="DIR", help="also write one legacy-VTK file per saved time (ParaView)"
    )
    simulate.add_argument(
        "--force", action="store_true", help="run even past the work and output-size limits"
    )
    simulate.add_argument("--quiet", action="store_true", help="no work estimate or progress")
    for command in (demo, simulate):  # also after the command; SUPPRESS keeps the top level's
        command.add_argument(
            "--no-cache",
            action="store_true",
            default=argparse.SUPPRESS,
            help="do not use the persistent compilation cache",
        )
    simulate.add_argument("--list", action="store_true", help="list the built-in scenes")
    simulate.add_argument(
        "--example", action="store_true", help="print an annotated example scene file (TOML)"
    )

    commands.add_parser(
        "lecture",
        prog="spinax lecture",
        help="the lecture's worked examples",
        description="Print the results of the lecture's eight worked examples (docs/lecture.md), "
        "computed with spinax, including the quaternion-rate erratum of example 7.",
    )
    for name, help_text in (("bench", "speed vs accuracy benchmarks"), ("fit", "fit inertia")):
        commands.add_parser(name, help=help_text, add_help=False)
    return parser


def _interruptible(command):
    """Ctrl-C at any moment (imports, compilation, stepping, writing): one line on stderr and
    exit status 130. Run as the command (``argv`` None), the process then ends at once
    (``os._exit``): every file is already safe (written whole or not at all), and an interpreter
    teardown during an interrupted XLA compilation can crash with a segmentation fault."""
    import functools

    @functools.wraps(command)
    def main(argv: list[str] | None = None) -> int:
        try:
            status = command(argv)
        except KeyboardInterrupt:
            print("spinax: interrupted", file=sys.stderr)
            status = 130
        if status == 130 and argv is None:
            import os
            import signal

            signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C changes nothing
            for stream in (sys.stdout, sys.stderr):
                stream.flush()
            os._exit(130)
        return status

    return main


@_interruptible
def main(argv: list[str] | None = None) -> int:
    """Run the ``spinax`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit
    status: 0 on success, 1 on bad input (with a message on stderr), 2 on bad usage."""
    argv = sys.argv[1:] if argv is None else list(argv)
    no_cache = bool(argv) and argv[0] == "--no-cache"  # a top-level option, before COMMAND
    if argv[no_cache:] and argv[no_cache] == "fit":
        return _fit_command(argv[no_cache + 1 :], no_cache)
    if argv[no_cache:] and argv[no_cache] in _DELEGATED:
        return _delegate(argv[no_cache], argv[no_cache + 1 :])
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    if args.command is None:
        parser.print_help()
        return 0
    from ._cache import enable

    enable(args.no_cache)
    if args.command == "demo":
        from ._demo import run_demo

        return run_demo(args.out)
    if args.command == "simulate":
        from ._simulate import run_simulate

        return run_simulate(
            args.scene,
            out=args.out,
            extxyz=args.extxyz,
            vtk=args.vtk,
            force=args.force,
            quiet=args.quiet,
            list_=args.list,
            example=args.example,
        )
    from ._lecture import run_lecture

    return run_lecture()


# Not named _fit: importing the submodule _fit sets that attribute of this package.
def _fit_command(argv: list[str], no_cache: bool) -> int:
    """``spinax fit``: its options (``_fit_args``) answer ``--help`` and usage errors before
    JAX is imported; then the fit (``_fit``), with the compilation cache unless ``no_cache``."""
    from ._fit_args import parser

    try:
        args = parser().parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    from ._cache import enable

    enable(no_cache)
    from ._fit import run_fit

    return run_fit(args)


def _delegate(command: str, argv: list[str]) -> int:
    """``spinax bench``: hand the rest of the line to its own ``main`` (it measures
    compilation, so it never uses the compilation cache)."""
    import importlib

    module_name, function = _DELEGATED[command]
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        print(f"spinax {command}: not available ({error})", file=sys.stderr)
        return 1
    try:
        return int(getattr(module, function)(argv) or 0)
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 2)

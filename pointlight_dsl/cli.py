"""pldc: the command line (docs/format.md §5).

Exit status: 0 success; 2 a bad spec, bad option or bad input file (one line
per problem on stderr, no traceback); 1 an internal error.  Every output is
written atomically (see output.py).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import traceback
from pathlib import Path
from typing import Sequence

from . import backends as backend_registry
from ._version import __version__
from .compiler.document import DEFAULT_MAX_SAMPLES, MAX_SAMPLES_ENV, compile_file
from .compiler.expand import spec_document
from .diagnostics import Diagnostic, SpecError
from .ir import to_json
from .spec.limits import add_output_cap, apply_output_cap
from .spec.macros import MACROS
from .output import Outputs

# Commands implemented in their own modules, imported only when used.  Each
# module has add_arguments(parser, command) and run(args, command) -> int.
EXTERNAL_COMMANDS = {
    "import-basic": ("pointlight_dsl.historical.basic_import", "read a 1981 input deck and write the equivalent spec"),
    "terak-replay": ("pointlight_dsl.historical.terak_replay", "replay a Terak stream or dump into PNG frames or an MP4"),
    "build": ("pointlight_dsl.build", "build every spec under a folder with the chosen backends (incremental)"),
    "verify": ("pointlight_dsl.build", "rebuild a built library and check it against its manifest"),
    "manipulations": ("pointlight_dsl.manipulations.command", "list the manipulations with their parameters and citations"),
    "design": ("pointlight_dsl.design.cli", "write the spec of every condition of a design, with conditions.csv and .json"),
    "methods": ("pointlight_dsl.methods.text", "write the Methods section (paragraph, parameter table, references) of specs or a design"),
    "models": ("pointlight_dsl.models.listing", "list the figure models with parameters, markers, segments and citations"),
    "fit": ("pointlight_dsl.fit.cli", "fit a recording (CSV, C3D, BVH) with sinusoids and write the spec, with an error report"),
    "jspsych": ("pointlight_dsl.design.jspsych", "write the jsPsych 8 plugin and an example experiment into a folder"),
    "gallery": ("pointlight_dsl.gallery.cli", "write a static site of a library: a card per display (figure, live player, spec), a page per design"),
}

COMMANDS = {
    "compile": "compile one spec with a backend",
    "check": "validate specs (files or folders); report every problem",
    "ir": "print the IR of a spec as JSON",
    "expand": "print the spec with its macros expanded (TOML)",
    "macros": "list the macros with their parameters",
    "backends": "list the backends",
    "schema": "print the JSON Schema of the spec format",
    **{name: summary for name, (_, summary) in EXTERNAL_COMMANDS.items()},
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run pldc with ``argv`` (default sys.argv[1:]); return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    _terminate_like_ctrl_c()
    try:
        return _dispatch(argv)
    except SpecError as e:
        _print_diagnostics(e.diagnostics)
        return 2
    except SystemExit as e:  # argparse: --help (0) or a bad option (2)
        return e.code if isinstance(e.code, int) else 2
    except KeyboardInterrupt as e:
        # Outputs are atomic: an interrupted job leaves its targets as they were.
        print("pldc: interrupted; no output was written", file=sys.stderr)
        return 143 if isinstance(e, Terminated) else 130
    except BrokenPipeError:
        # The reader went away (pldc ir spec | head): not our error.
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except Exception as e:  # pragma: no cover - the last resort
        if os.environ.get("PLDC_DEBUG"):
            traceback.print_exc()
        print(f"pldc: internal error: {type(e).__name__}: {e} (set PLDC_DEBUG=1 for a traceback)", file=sys.stderr)
        return 1


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C is: temporaries removed, helpers stopped."""


def _terminate_like_ctrl_c() -> None:
    import signal
    import threading

    def handler(signum, frame):
        raise Terminated()

    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
        signal.signal(signal.SIGTERM, handler)


def main_entry() -> None:
    sys.exit(main())


def _print_diagnostics(diags: Sequence[Diagnostic]) -> None:
    for d in diags:
        print(str(d), file=sys.stderr)


def _top_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pldc",
        description="Compile point-light display specs (TOML or JSON) into stimuli.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="commands:\n" + "\n".join(f"  {name:<14}{summary}" for name, summary in COMMANDS.items()),
    )
    p.add_argument("--version", action="version", version=f"pldc {__version__}")
    p.add_argument("command", choices=list(COMMANDS), metavar="COMMAND", help="one of the commands below")
    return p


def _dispatch(argv: list[str]) -> int:
    if not argv:
        _top_parser().print_help(sys.stderr)
        return 2
    if argv[0] in ("-h", "--help", "--version"):
        _top_parser().parse_args(argv)
        return 0
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        from .diagnostics import did_you_mean

        raise SpecError(Diagnostic(f"unknown command '{command}' (commands: {', '.join(COMMANDS)})", file="pldc", hint=did_you_mean(command, COMMANDS)))
    parser = argparse.ArgumentParser(prog=f"pldc {command}", description=COMMANDS[command])
    if command in EXTERNAL_COMMANDS:
        module = importlib.import_module(EXTERNAL_COMMANDS[command][0])
        module.add_arguments(parser, command)
        return module.run(parser.parse_args(rest), command)
    return globals()[f"_cmd_{command.replace('-', '_')}"](parser, rest)


def _add_max_samples(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--max-samples",
        type=int,
        default=None,
        metavar="N",
        help=f"refuse displays with more than N frames x dots (default {DEFAULT_MAX_SAMPLES:,}, or ${MAX_SAMPLES_ENV})",
    )
    add_output_cap(parser)


def _compile(path: str, args: argparse.Namespace, show_warnings: bool = True):
    apply_output_cap(args)
    compiled = compile_file(path, getattr(args, "max_samples", None))
    if show_warnings:
        _print_diagnostics(compiled.warnings)
    return compiled


def _cmd_compile(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    parser.epilog = "pldc compile --backend NAME --help lists that backend's own options"
    parser.add_argument("spec", help="the spec file (.toml or .json)")
    parser.add_argument("--backend", "-b", required=True, help=f"one of: {', '.join(backend_registry.BACKENDS)}")
    parser.add_argument("-o", "--output", help="output file; '-' for standard output (text backends)")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar and no warnings")
    _add_max_samples(parser)
    # First find the backend (its options join the parser), then parse all;
    # --help waits for the second pass, so that it lists the backend's options.
    first = argparse.ArgumentParser(add_help=False)
    first.add_argument("--backend", "-b")
    known, _ = first.parse_known_args(rest)
    if known.backend is None:
        parser.parse_args(rest)  # exits: prints --help, or says --backend is missing
        return 2
    backend = backend_registry.get(known.backend)
    backend_registry.options_parser(backend.name, parser)
    args = parser.parse_args(rest)
    compiled = _compile(args.spec, args, show_warnings=not args.quiet)
    if args.output == "-":
        if not backend.text:
            raise SpecError(Diagnostic(f"backend '{backend.name}' writes binary files: give -o FILE{backend.suffix}", file=args.spec))
        target = None
    else:
        target = Path(args.output) if args.output else Path(Path(args.spec).stem + backend.suffix)
    options = argparse.Namespace(**{k: v for k, v in vars(args).items() if k not in ("spec", "backend", "output", "quiet", "max_samples")})
    job = backend_registry.Job(
        compiled.display,
        Outputs(target, inputs=(args.spec,)),
        options,
        source=compiled.source,
        quiet=args.quiet,
        on_warning=None if args.quiet else (lambda d: _print_diagnostics([d])),
    )
    backend_registry.render(job, backend.name)
    return 0


def spec_files(paths: Sequence[str]) -> list[str]:
    """Spec files named, or found under the folders named, in a stable order."""
    from .build import discover

    found = []
    for p in paths:
        if Path(p).is_dir():
            found.extend(str(f) for f in discover(Path(p)))
        else:
            found.append(p)
    return found


def _cmd_check(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    parser.add_argument("paths", nargs="+", metavar="SPEC_OR_DIR")
    parser.add_argument("--strict", action="store_true", help="treat warnings as errors")
    _add_max_samples(parser)
    args = parser.parse_args(rest)
    files = spec_files(args.paths)
    if not files:
        raise SpecError(Diagnostic("no .toml or .json specs found", file=" ".join(args.paths)))
    bad = 0
    for f in files:
        try:
            from .design.cli import check_path

            warnings = check_path(f, args.max_samples)  # None: not a design
            if warnings is None:
                warnings = _compile(f, args).warnings
            else:
                _print_diagnostics(warnings)
            bad += bool(args.strict and warnings)
        except SpecError as e:
            _print_diagnostics(e.diagnostics)
            bad += 1
    print(f"pldc check: {len(files)} spec{'s' * (len(files) != 1)}, {bad} with problems", file=sys.stderr)
    return 2 if bad else 0


def _print_compiled(parser: argparse.ArgumentParser, rest: list[str], render) -> int:
    """Compile one spec and write ``render(display)`` to stdout or -o FILE."""
    parser.add_argument("spec")
    parser.add_argument("-o", "--output", help="write to this file instead of standard output")
    _add_max_samples(parser)
    args = parser.parse_args(rest)
    text = render(_compile(args.spec, args).display)
    with Outputs(None if args.output in (None, "-") else Path(args.output), inputs=(args.spec,)) as out, out.open() as f:
        f.write(text.encode())
    return 0


def _cmd_ir(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    return _print_compiled(parser, rest, lambda display: json.dumps(to_json(display), indent=2) + "\n")


def _cmd_expand(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    import tomli_w

    return _print_compiled(parser, rest, lambda display: tomli_w.dumps(spec_document(display)))


def _cmd_macros(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    parser.parse_args(rest)
    lines = []
    for m in MACROS.values():
        lines.append(m.signature())
        lines.append(f"    {m.doc}")
        for p in m.params:
            extra = ", ".join(x for x in ("angle" if p.kind == "angle" else "", p.describe_range()) if x)
            default = "required" if p.required else f"default {p.default:g}"
            lines.append(f"    {p.name:<8} {p.doc} ({default}{'; ' + extra if extra else ''})")
        lines.append("")
    sys.stdout.write("\n".join(lines))
    return 0


def _cmd_backends(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    parser.parse_args(rest)
    for b in backend_registry.BACKENDS.values():
        print(f"{b.name:<7}{b.suffix:<6}{b.summary}")
    return 0


def _cmd_schema(parser: argparse.ArgumentParser, rest: list[str]) -> int:
    from .spec.schema import installed_schema_text

    parser.parse_args(rest)
    sys.stdout.write(installed_schema_text())
    return 0

"""prt-cook: the asset cooker's command line.

  prt-cook SCENE.toml -o OUT.prtb [--jobs N] [--force] [--quiet] [--cache-dir DIR] [--depfile FILE]
      cook a scene manifest (docs/cooker.md) into a bundle, reusing cached stages
  prt-cook info BUNDLE [--json]
      validate a bundle and print a summary

Errors print one line naming the file and the problem and exit with status 1; nothing
half-written is left behind."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from ..bundle import BundleError
from ..bundle.summary import format_summary, summarize


def info(arguments: argparse.Namespace) -> int:
    try:
        summary = summarize(arguments.bundle)
    except BundleError as error:
        print(f"prt-cook info: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"prt-cook info: {arguments.bundle}: cannot read ({error.strerror or error})", file=sys.stderr)
        return 1
    if arguments.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        print(format_summary(summary))
    return 0


def cook_command(arguments: argparse.Namespace) -> int:
    from ..cook import CookError, cook

    def show_warning(message, category, filename, lineno, file=None, line=None):
        if not arguments.quiet:
            print(f"prt-cook: warning: {message}", file=sys.stderr)

    warnings.showwarning = show_warning
    try:
        summary = cook(arguments.scene, arguments.output, jobs=arguments.jobs, force=arguments.force,
                       quiet=arguments.quiet, cache_dir=arguments.cache_dir, depfile=arguments.depfile)
    except CookError as error:
        print(f"prt-cook: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"prt-cook: {getattr(error, 'filename', '') or ''}: {error.strerror or error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("prt-cook: interrupted; no output written", file=sys.stderr)
        return 130
    if not arguments.quiet:
        print(summary.line())
    return 0


def build_parsers() -> tuple[argparse.ArgumentParser, argparse.ArgumentParser]:
    cook_parser = argparse.ArgumentParser(prog="prt-cook", description=__doc__,
                                          formatter_class=argparse.RawDescriptionHelpFormatter)
    cook_parser.add_argument("scene", help="scene manifest (.toml)")
    cook_parser.add_argument("-o", "--output", required=True, help="bundle to write (.prtb)")
    cook_parser.add_argument("--jobs", type=int, default=0, help="baker threads (default: all cores)")
    cook_parser.add_argument("--force", action="store_true", help="ignore the stage cache")
    cook_parser.add_argument("--quiet", action="store_true", help="no progress bars, warnings or summary")
    cook_parser.add_argument("--cache-dir", default=None,
                             help="stage cache folder (default: .prt-cook-cache beside the output)")
    cook_parser.add_argument("--depfile", default=None, help="write a Make-style depfile of every input read")
    info_parser = argparse.ArgumentParser(prog="prt-cook info", description="validate a bundle and print a summary")
    info_parser.add_argument("bundle", help="path of a .prtb bundle")
    info_parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    return cook_parser, info_parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    cook_parser, info_parser = build_parsers()
    if argv[:1] == ["info"]:
        return info(info_parser.parse_args(argv[1:]))
    arguments = cook_parser.parse_args(argv)
    if arguments.jobs < 0:
        cook_parser.error("--jobs must be >= 0")
    return cook_command(arguments)


if __name__ == "__main__":
    raise SystemExit(main())

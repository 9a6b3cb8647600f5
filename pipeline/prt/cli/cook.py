"""prt-cook: the asset cooker's command line.

  prt-cook SCENE.toml -o OUT.prtb [--jobs N] [--force] [--quiet] [--cache-dir DIR] [--depfile FILE]
      cook a scene manifest (docs/cooker.md) into a bundle, reusing cached stages
  prt-cook info BUNDLE [--json]
      validate a bundle and print a summary

Errors print one line naming the file and the problem and exit with status 1; nothing
half-written is left behind. SIGINT (Ctrl-C) and SIGTERM stop the cook, print one line and
exit with status 130 and 143 (128 + the signal's number), leaving no output and no
temporary file."""

from __future__ import annotations

import argparse
import json
import os
import signal
import stat
import sys
import warnings

from ..bundle import BundleError
from ..bundle.summary import format_summary, summarize
from . import quiet_broken_pipe


class Interrupted(KeyboardInterrupt):
    """A SIGINT or SIGTERM stopping the cook."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _Signals:
    """SIGINT and SIGTERM handlers for the cook: each records the signal and raises
    Interrupted. Some libraries swallow the exception where it lands (trimesh wraps its
    optional imports in `except BaseException`), so the cook also calls check() between
    stages and from the bake's progress callback: a recorded signal is raised again there.
    Python runs handlers between bytecodes only: during a native call that holds the GIL
    (xatlas) the signal takes effect when the call returns."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.signum: int | None = None
        self.finishing = False
        self.previous = {}

    def handler(self, signum, frame):
        if self.signum is None:
            self.signum = signum
        if not self.finishing:
            raise Interrupted(signum)

    def check(self) -> None:
        if self.signum is not None and not self.finishing:
            raise Interrupted(self.signum)

    def __enter__(self):
        for number in self.SIGNALS:
            try:
                self.previous[number] = signal.signal(number, self.handler)
            except (ValueError, OSError):  # not the main thread
                pass
        return self

    def __exit__(self, *exc):
        self.finishing = True
        for number, previous in self.previous.items():
            signal.signal(number, previous)
        self.previous = {}
        return False


def _not_regular(path: str) -> str | None:
    """Why `path` is not a regular file to read, or None (missing files are left to the reader)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as error:
        return f"cannot read ({error.strerror or error})"
    if stat.S_ISREG(mode):
        return None
    from ..cook.files import kind_of

    return f"not a regular file ({kind_of(mode)})"


def info(arguments: argparse.Namespace) -> int:
    problem = _not_regular(arguments.bundle)  # a FIFO would block the read forever
    if problem is not None:
        print(f"prt-cook info: {arguments.bundle}: {problem}", file=sys.stderr)
        return 1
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


def _interrupted(arguments: argparse.Namespace, signals: _Signals, error: BaseException) -> int:
    signals.finishing = True
    number = int(getattr(error, "signum", None) or signals.signum or signal.SIGINT)
    print(f"prt-cook: {arguments.scene}: interrupted ({signal.Signals(number).name}); the cook stopped",
          file=sys.stderr)
    return 128 + number


def cook_command(arguments: argparse.Namespace) -> int:
    signals = _Signals()
    with signals:  # installed before the cooker's (slow) imports
        try:
            from ..cook import CookError, cook
        except KeyboardInterrupt as error:
            return _interrupted(arguments, signals, error)

        def show_warning(message, category, filename, lineno, file=None, line=None):
            if not arguments.quiet:
                print(f"prt-cook: warning: {message}", file=sys.stderr)

        warnings.showwarning = show_warning
        try:
            summary = cook(arguments.scene, arguments.output, jobs=arguments.jobs, force=arguments.force,
                           quiet=arguments.quiet, cache_dir=arguments.cache_dir, depfile=arguments.depfile,
                           cancel=signals.check, scheduler=arguments.scheduler)
            signals.check()  # a signal some library swallowed after the last check
        except Exception as error:
            signals.finishing = True
            if signals.signum is not None:  # whatever failed, it failed because of the signal
                return _interrupted(arguments, signals, error)
            if isinstance(error, CookError):
                print(f"prt-cook: {error}", file=sys.stderr)
            elif isinstance(error, OSError):
                print(f"prt-cook: {getattr(error, 'filename', '') or arguments.scene}: {error.strerror or error}",
                      file=sys.stderr)
            elif os.environ.get("PRT_COOK_TRACEBACK"):
                raise
            else:  # a failure no check foresaw: still one line (PRT_COOK_TRACEBACK=1 shows the traceback)
                print(f"prt-cook: {arguments.scene}: unexpected error ({type(error).__name__}: {error})",
                      file=sys.stderr)
            return 1
        except KeyboardInterrupt as error:
            return _interrupted(arguments, signals, error)
    if not arguments.quiet:
        print(summary.line())
        if arguments.timings:
            stages = summary.stage_seconds.items()
            print("stages: " + ", ".join(f"{stage} {seconds:.2f} s" for stage, seconds in stages))
            print("peak memory by the end of each stage: " + ", ".join(
                f"{stage} {peak / 2**20:,.0f} MiB" for stage, peak in summary.stage_peak_rss.items())
                + (f"; the xatlas child process {summary.xatlas_peak_rss / 2**20:,.0f} MiB"
                   if summary.xatlas_peak_rss else ""))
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
    cook_parser.add_argument("--timings", action="store_true",
                             help="also print the wall time and peak memory of every stage")
    cook_parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                             help="bake the lightmap pages on a Dask cluster: tcp://HOST:PORT of its scheduler, or "
                                  "local:N to start N local workers (docs/distributed.md); default: this process")
    info_parser = argparse.ArgumentParser(prog="prt-cook info", description="validate a bundle and print a summary")
    info_parser.add_argument("bundle", help="path of a .prtb bundle")
    info_parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    return cook_parser, info_parser


@quiet_broken_pipe
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    cook_parser, info_parser = build_parsers()
    if argv[:1] == ["info"]:
        return info(info_parser.parse_args(argv[1:]))
    arguments = cook_parser.parse_args(argv)
    from ..baker import MAX_THREADS

    if not 0 <= arguments.jobs <= MAX_THREADS:
        cook_parser.error(f"--jobs must be 0 (every core) to {MAX_THREADS}")
    return cook_command(arguments)


if __name__ == "__main__":
    raise SystemExit(main())

"""The command-line tools (prt-cook, prt-probe, prt-contact-sheet, prt-sh-demo): argument
parsing and output only; what they compute lives in the library modules."""

from __future__ import annotations

import functools
import os
import sys


def quiet_broken_pipe(main):
    """A tool whose output is cut short by its reader (`prt-cook info B | head`) exits quietly
    instead of printing a BrokenPipeError traceback: the rest of its output goes nowhere."""

    @functools.wraps(main)
    def run(*args, **kwargs):
        try:
            return main(*args, **kwargs)
        except BrokenPipeError:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 1

    return run

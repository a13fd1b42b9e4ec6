"""What `scout-generate` and `scout-convert` share as command lines: user errors as one line with exit status 2,
and SIGTERM handled like Ctrl-C.

A user error (a bad argument, an existing output folder, a recording that breaks the format) is an
`InputError` (or one of the extra types a CLI names): one line on stderr, exit status 2, no traceback. Any
other exception is a bug and keeps its traceback. SIGTERM (what `timeout`, SLURM and `kill` send) raises
`KeyboardInterrupt` like Ctrl-C, so the same clean-up runs (workers stopped, the staging folder removed);
the exit status is then 128 + the signal number (130 for Ctrl-C, 143 for SIGTERM), as a shell reports it.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable
from typing import NoReturn

from lerobot_scout.converters.rollout_format import InputError

USER_ERROR_STATUS = 2


class Interrupted(KeyboardInterrupt):
    """A termination signal, raised where the main thread is so that `finally`/`except BaseException` clean up."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"signal {signal.Signals(signum).name}")
        self.signum = signum


def _raise_interrupted(signum: int, frame: object) -> None:
    raise Interrupted(signum)


class OneLineArgumentParser(argparse.ArgumentParser):
    """argparse, with its own usage errors (a missing or malformed option) also as one line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(USER_ERROR_STATUS, f"{self.prog}: error: {message} (see --help)\n")


def run_cli(prog: str, body: Callable[[], None], user_errors: tuple[type[BaseException], ...] = ()) -> None:
    """Run a CLI's `body` with SIGTERM turned into an interrupt and user errors turned into exit status 2."""
    signal.signal(signal.SIGTERM, _raise_interrupted)
    try:
        body()
    except (InputError, *user_errors) as error:
        print(f"{prog}: error: {error}", file=sys.stderr)
        raise SystemExit(USER_ERROR_STATUS) from None
    except KeyboardInterrupt as interrupt:
        signum = interrupt.signum if isinstance(interrupt, Interrupted) else signal.SIGINT
        print(f"{prog}: interrupted by {signal.Signals(signum).name}; the partial output was removed",
              file=sys.stderr)
        raise SystemExit(128 + signum) from None

"""The ``deixis`` command. Each subcommand lives in ``deixis.commands.<name>`` and exposes
``register(subparsers)``; this module only dispatches and turns user errors into one line on stderr."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import signal
import sys
import threading
import warnings

from deixis import __version__, commands
from deixis.errors import DeixisError, DeprecatedKeyWarning, GuessWarning


#: The longest message printed: a value quoted in full (a YAML alias bomb expands to megabytes) is cut.
MAX_MESSAGE = 600


class Parser(argparse.ArgumentParser):
    """argparse with the project's error contract: a bad flag is one line on stderr, not the usage block."""

    def error(self, message: str):
        self.exit(2, f"deixis: error: {self.prog}: {one_line(message)} (see `{self.prog} --help`)\n")


def one_line(text: str) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= MAX_MESSAGE else text[: MAX_MESSAGE - 20] + f" ... ({len(text):,} characters)"


_PYTHON_SHOW_WARNING = warnings.showwarning


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, (GuessWarning, DeprecatedKeyWarning)):
        print(f"deixis: warning: {one_line(message)}", file=sys.stderr)
    else:
        _PYTHON_SHOW_WARNING(message, category, filename, lineno, file, line)


#: Whether Ctrl-C came during this command. A C extension that is being imported when it comes (numpy's, mid
#: start-up) turns the KeyboardInterrupt into an ImportError; the flag says what that ImportError really was.
_interrupted = False


def _on_interrupt(signum, frame):
    global _interrupted
    _interrupted = True
    raise KeyboardInterrupt


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="deixis", description="Human-like pointing for a simulated humanoid.")
    parser.add_argument("--version", action="version", version=f"deixis {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"deixis.commands.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    global _interrupted
    _interrupted = False
    if threading.current_thread() is threading.main_thread():  # signal handlers belong to the main thread
        signal.signal(signal.SIGINT, _on_interrupt)
    try:
        parser = build_parser()  # imports every command: Ctrl-C can come here too
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        with warnings.catch_warnings():
            # numpy's RuntimeWarnings (overflow, invalid value) are the symptom of data that is then refused in
            # one line, or measured as NaN and reported as such: they would only bury that line.
            warnings.filterwarnings("ignore", category=RuntimeWarning)
            warnings.showwarning = _show_warning
            return int(args.func(args) or 0)
    except DeixisError as err:
        print(f"deixis: error: {one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("deixis: interrupted", file=sys.stderr)
        return 130
    except ImportError:
        if not _interrupted:
            raise
        print("deixis: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `deixis info x | head`: the reader left; not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())

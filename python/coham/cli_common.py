"""What the command lines share: the consoles and the way an error ends a command."""

from __future__ import annotations

import os
import signal
import sys
import traceback
import typing
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape

from coham.errors import CohamError


class _Console(Console):
    """rich's console, with two changes for scripts:

    - a message (a plain string) is never hard-wrapped: rich breaks text at the console's width,
      which without a terminal is 80 columns or ``$COLUMNS`` whatever the text, so a path in a
      message moved the line break and a script's ``grep "from schema version 1 to 3"`` failed
      on one machine and passed on another. A sentence is one line; a terminal wraps it for the
      eye. Tables and other renderables still adapt to the width.
    - a closed pipe (``coham summary RUN | head``) ends the command with exit status 0, as for
      any Unix filter (rich exits 1).
    """

    def print(self, *objects: typing.Any, soft_wrap: bool | None = None, **kwargs: typing.Any) -> None:
        if soft_wrap is None and all(isinstance(o, str) for o in objects):
            soft_wrap = True
        super().print(*objects, soft_wrap=soft_wrap, **kwargs)

    def on_broken_pipe(self) -> None:
        _silence_stdout()
        raise SystemExit(0)


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush does not fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


console = _Console()
err_console = _Console(stderr=True)


def echo(text: str) -> None:
    """Plain text on stdout (JSON, CSV, tables for scripts), ending the command with exit
    status 0 if the reader has gone (``coham summary RUN --json | head``): typer's own echo
    would end it with 1."""
    try:
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        raise SystemExit(0) from None


def fail(e: Exception) -> typer.Exit:
    """Print ``e`` unwrapped on stderr (greppable) and end the command with exit status 2."""
    # escape: messages quote headers such as 'time [ms]', which rich would take for markup.
    err_console.print(f"[bold red]error:[/] {escape(str(e))}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


class Terminated(BaseException):
    """SIGTERM arrived: unwinds like Ctrl-C, so every ``finally`` and every temporary-file
    clean-up runs (``write_table`` removes its temporary file on any exception)."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated()


def _os_message(e: OSError) -> str:
    where = e.filename if e.filename is not None else "output"
    if e.filename2 is not None:
        where = f"{e.filename} -> {e.filename2}"
    return f"{where}: {e.strerror or e}"


_METAVARS = {Path: "PATH", float: "NUMBER", int: "INTEGER", str: "TEXT"}


def tidy_metavars(command):
    """Readable help placeholders everywhere: arguments by their name (``RUN...``), options by
    their type (``PATH``, ``NUMBER``, ``TEXT``) where no explicit metavar was given (typer's own
    read ``{db}`` and ``<list[Path]>``). ``command`` is the command tree typer builds (typer
    vendors click: it is handled through its attributes, with a fallback to typer's own)."""
    for param in getattr(command, "params", []):
        if getattr(param, "metavar", "given") is not None or getattr(param, "is_flag", False):
            continue
        if getattr(param, "param_type_name", None) == "argument":
            param.metavar = (param.name or "arg").upper() + ("..." if param.nargs == -1 else "")
            continue
        ann = getattr(getattr(param, "type_descriptor", None), "annotation", None)
        if typing.get_origin(ann) is list:
            ann = (typing.get_args(ann) or (str,))[0]
        if ann in _METAVARS:
            param.metavar = _METAVARS[ann]
    for sub in getattr(command, "commands", {}).values():
        tidy_metavars(sub)
    return command


def run_app(app: typer.Typer) -> None:
    """Run a typer app as a command line: errors end in ``error: ...`` and exit status 2, never
    in a traceback (``COHAM_DEBUG=1`` prints it for a bug report); SIGTERM cleans up like
    Ctrl-C (exit 143; Ctrl-C 130); a closed pipe (``coham ... | head``) ends quietly with 0."""
    signal.signal(signal.SIGTERM, _on_sigterm)
    debug = os.environ.get("COHAM_DEBUG", "") not in ("", "0")
    try:
        try:
            tidy_metavars(typer.main.get_command(app))()
        finally:
            sys.stdout.flush()  # a closed pipe shows here, inside the handlers below
    except BrokenPipeError:
        _silence_stdout()  # the reader went away: nothing more to say
        sys.exit(0)
    except Terminated:
        err_console.print("terminated", highlight=False)
        sys.exit(143)
    except KeyboardInterrupt:
        err_console.print("interrupted", highlight=False)
        sys.exit(130)
    except CohamError as e:
        raise SystemExit(fail(e).exit_code) from None
    except OSError as e:
        if debug:
            traceback.print_exc()
        raise SystemExit(fail(CohamError(_os_message(e))).exit_code) from None
    except MemoryError:
        raise SystemExit(
            fail(CohamError("out of memory (try a shorter log or a lower rate)")).exit_code
        ) from None
    except Exception as e:  # a bug: say so in one line, not a traceback
        if debug:
            traceback.print_exc()
        msg = (
            f"internal error ({type(e).__name__}: {e}); please report it (COHAM_DEBUG=1 shows the traceback)"
        )
        raise SystemExit(fail(CohamError(msg)).exit_code) from None


def progress_runner(label: str):
    """A rich progress bar and the callback that drives it."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    bar = Progress(
        TextColumn(label),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
    task = bar.add_task(label, total=1)

    def update(done: int, total: int) -> None:
        bar.update(task, completed=done, total=total)

    return bar, update

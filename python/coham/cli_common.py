"""What the command lines share: the consoles and the way an error ends a command."""

from __future__ import annotations

import typer
from rich.console import Console
from rich.markup import escape

console = Console()
err_console = Console(stderr=True)


def fail(e: Exception) -> typer.Exit:
    """Print ``e`` unwrapped on stderr (greppable) and end the command with exit status 2."""
    # escape: messages quote headers such as 'time [ms]', which rich would take for markup.
    err_console.print(f"[bold red]error:[/] {escape(str(e))}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)

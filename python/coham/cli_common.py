"""What the command lines share: the consoles and the way an error ends a command."""

from __future__ import annotations

import typer
from rich.console import Console

console = Console()
err_console = Console(stderr=True)


def fail(e: Exception) -> typer.Exit:
    """Print ``e`` unwrapped on stderr (greppable) and end the command with exit status 2."""
    err_console.print(f"[bold red]error:[/] {e}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)

"""`python -m insertionctl` = the `insertionctl` command."""

from insertionctl.cli import app

app(prog_name="insertionctl")

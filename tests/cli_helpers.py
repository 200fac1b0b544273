"""Running the CLI in tests: success, or exit code 2 with one clear message."""

from __future__ import annotations

from typer.testing import CliRunner

from subsymbolic.cli import app

runner = CliRunner()


def invoke_ok(args: list[str]) -> str:
    """Run ``subsymbolic ARGS``; assert exit code 0; return the output."""
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return result.output


def invoke_bad(args: list[str], *fragments: str) -> str:
    """Run ``subsymbolic ARGS``; assert exit code 2, no traceback, and every fragment shown."""
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    text = " ".join(result.output.split())
    for fragment in fragments:
        assert fragment in text, result.output
    return result.output

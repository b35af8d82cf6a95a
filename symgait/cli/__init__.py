"""The ``symgait`` command line: a thin layer of click over the library.

Every command parses and checks its arguments, calls one library function and prints. Errors in
the user's input end with one line on stderr and exit code 2. The commands live in one module per
kind (one gait, runs, benches); this module gathers them into the group.
"""

from __future__ import annotations

import click

from symgait.paths import DataDirError

from ._bench import bench
from ._gait_commands import ablate, replay, simulate, validate
from ._options import EXIT_USAGE, CLIError
from ._run_commands import evolve, export, study, table

__all__ = ["cli", "main", "CLIError", "EXIT_USAGE"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="symgait")
def cli():
    """Evolve readable CPG walking controllers for the DARwIn-OP by genetic programming."""



def main(argv=None) -> int:
    """Entry point: click in non-standalone mode so that usage errors stay one line."""
    try:
        cli.main(args=argv, prog_name="symgait", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("symgait: aborted", err=True)
        return 130
    except click.UsageError as exc:
        click.echo(f"symgait: error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except click.ClickException as exc:
        click.echo(f"symgait: error: {exc.format_message()}", err=True)
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except DataDirError as exc:
        click.echo(f"symgait: error: {exc}", err=True)
        return EXIT_USAGE
    return 0


for _command in (simulate, ablate, validate, evolve, table, export, replay, study, bench):
    cli.add_command(_command)

"""``tamgen batch SPEC -o DIR``: the command line of :mod:`tamgen.batch`."""

from __future__ import annotations

from pathlib import Path

import click

from ..batch import batch_steps, default_jobs, plan_batch, run_batch
from ..batch_index import INDEX_JSON, INDEX_PNG
from ..batch_spec import read_spec
from ..errors import PackError
from ..messages import say, waited
from .options import quiet_option


@click.command("batch")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="Batch folder: one pack folder per entry, plus index.json and index.png.")
@click.option("-j", "--jobs", type=click.IntRange(1, None), default=default_jobs,
              show_default="the number of CPUs", help="Packs generated at once, one process each.")
@click.option("--force", is_flag=True,
              help="Regenerate packs that are already complete, and replace packs in the "
                   "folder made with other parameters.")
@quiet_option("No progress bar or summary (failures and warnings still show).")
def batch_cmd(spec, output, jobs, force, quiet):
    """Generate every pack listed in SPEC (TOML or JSON) into OUTPUT.

    Each entry names a pack and gives its preset, seed and parameter
    overrides (`set`); a range of seeds or values expands into several packs.
    Packs already complete in OUTPUT are skipped.  A pack that fails is
    reported by name and the others carry on; the exit code is then 1.
    OUTPUT/index.json lists every pack and OUTPUT/index.png shows them all.
    See the README for the spec's format.
    """
    from ..progress import progress_bar

    spec_path = Path(spec)
    batch = read_spec(spec_path)
    todo, _, _ = plan_batch(batch, output, force)

    def on_failure(name: str, why: str) -> None:
        click.echo(f"tamgen: batch: pack {name} failed: {why}", err=True)

    with progress_bar(batch_steps(todo), f"batch ({len(todo)} packs)", quiet) as bar:
        result = run_batch(batch, output, n_jobs=jobs, force=force, progress=bar.update,
                           on_failure=on_failure, spec_name=spec_path.name)
    done = f"{len(result.generated)} generated"
    if result.skipped:
        done += f", {len(result.skipped)} already complete"
    if result.failed:
        done += f", {len(result.failed)} failed"
    say(f"wrote {output}: {len(batch)} packs ({done}) in {waited():.1f} s; "
        f"pick one from {Path(output) / INDEX_PNG} ({INDEX_JSON} lists them)", quiet)
    if result.failed:
        raise PackError(f"{len(result.failed)} of {len(batch)} packs failed: "
                        + ", ".join(result.failed) + f"; the others are in {output}")
    return 0

"""``tamgen author``: a page that makes a pack live, on your own model, in the browser."""

from __future__ import annotations

from pathlib import Path

import click

from .options import quiet_option


@click.command("author")
@click.option("--pack", "pack", metavar="PACK",
              help="Start from this pack's preset, seed and parameters (a pack folder or a "
                   "bundled pack).  [default: the pencil preset, seed 0]")
@click.option("--mesh", "mesh", default="goblet", show_default=True, metavar="FILE|MODEL",
              help="The model the page shows first (a mesh file or a bundled model; the "
                   "page can switch, or take an uploaded OBJ, STL, PLY or GLB).")
@click.option("--save-dir", "save_dir", type=click.Path(file_okay=False, exists=True),
              help="The folder Save and Export write into (each under a name given on the "
                   "page).  [default: chosen in a folder dialog on the first Save]")
@click.option("--port", type=click.IntRange(0, 65535), default=0, show_default=True,
              help="Port on 127.0.0.1 (0: any free port).")
@click.option("--no-browser", is_flag=True,
              help="Print the page's address instead of opening a browser.")
@quiet_option()
def author_cmd(pack: str | None, mesh: str, save_dir: str | None, port: int,
               no_browser: bool, quiet: bool) -> None:
    """Open a page that regenerates the pack as you change its parameters, on your model.

    The server listens on 127.0.0.1 only; the page's address carries a random
    token that every request needs.  The address is printed on stdout.  Ctrl-C
    stops it.
    """
    from ..author.app import first_controls
    from ..author.server import AuthorServer
    from ..author.session import Session
    from ..errors import TamgenError
    from ..messages import say

    session = Session(Path(save_dir) if save_dir else None)
    try:
        start = first_controls(session, pack, mesh)
        try:
            server = AuthorServer(session, port, start)
        except OSError as exc:
            raise TamgenError(f"cannot listen on 127.0.0.1:{port} ({exc.strerror or exc}); "
                              "choose another --port, or 0 for any free one") from None
    except BaseException:
        session.close()
        raise
    try:
        # Warm: the generator's kernels loaded and the first pack made before the page asks.
        session.make(session.request(start["controls"]))
        click.echo(server.url)
        say(f"tamgen author: serving on 127.0.0.1:{server.port}; open the address above "
            "(it carries this session's token); Ctrl-C stops", quiet)
        if not no_browser:
            import webbrowser

            webbrowser.open(server.url)
        server.serve_forever(poll_interval=0.2)
    finally:
        server.server_close()
        session.close()

"""``freqscoot explore --config CASE [--port N]``: the explorer as a web page (Voilà).

Voilà runs a one-cell notebook that displays :func:`freqscoot.explore` and serves only its
output (no code, no notebook UI) on 127.0.0.1 — never on another interface: the page runs
a Python kernel, so it is for the user at this machine.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from ..config import load_config
from ..errors import FreqscootError, missing_extra
from ..files import check_not_input, check_suffix, config_input
from .state import default_save_name

#: Voilà's own default port.
DEFAULT_PORT = 8866
#: The only interface the server listens on.
HOST = "127.0.0.1"


def notebook_json(config: str, save_path: str) -> str:
    """The one-cell notebook Voilà renders: ``freqscoot.explore(config, save_path=...)``."""
    code = f"import freqscoot\nfreqscoot.explore({config!r}, save_path={save_path!r})"
    nb = {"cells": [{"cell_type": "code", "execution_count": None, "id": "explore", "metadata": {},
                     "outputs": [], "source": code}],
          "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}},
          "nbformat": 4, "nbformat_minor": 5}
    return json.dumps(nb, indent=1)


def voila_argv(notebook: Path, port: int) -> list[str]:
    """Voilà's command line: loopback only, this port or none (no retry on the next ports),
    no browser."""
    return [str(notebook), f"--Voila.port={port}", f"--Voila.ip={HOST}", "--Voila.port_retries=0", "--no-browser"]


def add_parser(sub) -> None:
    """Register ``explore`` on the main CLI's subparsers."""
    p = sub.add_parser("explore", help="interactive explorer as a web page (Voilà, on 127.0.0.1)",
                       description="Serve the interactive explorer (sliders, live PSDs, modes, comfort and "
                       "road-holding metrics, save as TOML) as a web page on 127.0.0.1; stop with Ctrl-C. "
                       "Needs pip install 'freqscoot[explore]'.")
    p.add_argument("--config", required=True, metavar="CASE", help="case name or TOML file")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, metavar="N",
                   help=f"TCP port on 127.0.0.1 (default {DEFAULT_PORT})")
    p.add_argument("--save-as", metavar="OUT.toml", help="default file of the save button "
                   "(default ./NAME-explored.toml: the case name or the TOML file's own name)")
    p.set_defaults(func=cmd_explore)


def cmd_explore(args) -> None:
    if not 1 <= args.port <= 65535:
        raise FreqscootError("--port", args.port, "must be a TCP port, 1-65535")
    cfg = load_config(args.config)                     # bad input: one line, before any server starts
    src = Path(str(cfg.source))
    config = str(src.resolve()) if src.suffix.lower() == ".toml" else str(cfg.source)
    save = Path(args.save_as or default_save_name(cfg)).resolve()
    check_not_input("--save-as", save, [config_input(cfg)])
    check_suffix("--save-as", save, [".toml"])            # the save button writes a case file
    try:
        from voila.app import Voila
    except ModuleNotFoundError:
        raise missing_extra("explore", "voila", "explore") from None
    with tempfile.TemporaryDirectory(prefix="freqscoot-explore-") as tmp:
        nb = Path(tmp) / "freqscoot-explorer.ipynb"
        nb.write_text(notebook_json(config, str(save)), encoding="utf-8")
        print(f"freqscoot explore: http://{HOST}:{args.port}/ (Ctrl-C stops)", file=sys.stderr, flush=True)
        Voila.launch_instance(argv=voila_argv(nb, args.port))

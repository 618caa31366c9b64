"""Atomic output files that never overwrite an input.

Outputs are written to a temporary file in the target directory and moved into place
with ``os.replace`` (atomic on POSIX and Windows), so a crash or Ctrl-C never leaves
a half-written file, and a reader never sees one.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable

from .errors import FreqscootError


def _not_writable(field: str, given: "str | Path", parent: Path, exc: OSError) -> FreqscootError:
    """The error for an output whose folder cannot be made or written: when a file stands where
    a folder of the path should be (``f/x.csv`` with ``f`` a file), say so rather than the
    system's "File exists" / "Not a directory"."""
    for folder in (parent, *parent.parents):
        if folder.exists() or folder.is_symlink():
            if not folder.is_dir():
                return FreqscootError(field, str(given), f"its folder {str(folder)!r} is a file, not a folder; "
                                      "give a path inside a folder (or remove or rename that file)")
            break
    return FreqscootError(field, str(given), f"cannot be written ({exc.strerror or exc})")


def check_writable(field: str, out: "str | Path") -> Path:
    """Raise now, before any work, if ``out`` could not be written later: a temporary file is made
    in the nearest folder of its path that exists, and removed at once, so a read-only or virtual
    file system, a missing permission or a file in the way fails here. Folders still missing are
    not made here but by the write (:func:`atomic_open`): a run refused later leaves none behind.
    ``out`` itself is not touched."""
    out = Path(out)
    if out.is_dir():
        raise FreqscootError(field, str(out), "is a directory; give a file name")
    parent = Path(os.path.realpath(out)).parent
    probe = next((p for p in (parent, *parent.parents) if p.exists() or p.is_symlink()), parent)
    try:
        if not probe.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(probe))
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".check", dir=probe)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise _not_writable(field, out, parent, exc) from None
    return out


def check_not_input(field: str, out: "str | Path", inputs: Iterable["str | Path | None"]) -> Path:
    """Raise if ``out`` is one of the ``inputs`` (same file after resolving links), or cannot be
    written (:func:`check_writable`): every command checks its outputs so before any work."""
    out = check_writable(field, out)
    for inp in inputs:
        if inp is None:
            continue
        p = Path(inp)
        if p.exists() and out.exists() and os.path.samefile(p, out):
            raise FreqscootError(field, str(out), "would overwrite an input file; choose another output path")
        # realpath, not Path.resolve: a symbolic-link loop given as an input raised RuntimeError (a
        # traceback); the reader then says what is wrong with it.
        if os.path.realpath(p) == os.path.realpath(out):
            raise FreqscootError(field, str(out), "would overwrite an input file; choose another output path")
    return out


def config_input(config) -> "Path | None":
    """The input file behind a configuration argument (``--config``, a design of ``compare``), for
    :func:`check_not_input`: None for a shipped case name, else its path, whatever the suffix
    (:func:`freqscoot.config.load_config` reads any existing file as TOML, so ``--config b.csv``
    is an input too). A :class:`~freqscoot.config.Config` stands for its ``source`` if that is a file."""
    from .config import SHIPPED, Config

    if config is None:
        return None
    if isinstance(config, Config):
        src = Path(str(config.source))
        return src if str(config.source) not in SHIPPED and src.is_file() else None
    return None if str(config) in SHIPPED else Path(config)


def missing_input(path: "str | Path", what: str) -> "str | None":
    """Why ``path`` cannot be read as ``what`` (e.g. "data file"), or None when it is a file: a
    folder, a broken link and a device or pipe are said to be one (they read as "not found"),
    anything else missing is "not found"."""
    path = Path(path)
    if path.is_file():
        return None
    if path.is_dir():
        return f"is a folder, not a {what}"
    if path.is_symlink():
        # A link to nothing (or to itself) read as "not found" while `ls` lists it.
        return f"is a symbolic link to nothing ({os.readlink(path)!r}; broken, or a loop), not a {what}"
    if path.exists():
        # A device, pipe or socket (/dev/null read as "not found").
        return f"is not a regular file (a device, pipe or socket), not a {what}"
    return f"{what} not found"


def decode_text(raw: bytes) -> str:
    """Text of a TOML input file (a sidecar, a configuration) as editors save it: UTF-8 with or without
    a byte-order mark (Windows Notepad writes one), or UTF-16 with its mark (Notepad's "Unicode").
    Raises ``UnicodeDecodeError`` for bytes that are none of these; the caller names the file."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        return raw.decode("utf-16")
    return raw.decode("utf-8-sig")


def check_suffix(field: str, path: "str | Path", suffixes: Iterable[str], why: str = "") -> Path:
    """Return ``path`` as a Path, or raise unless its suffix is one of ``suffixes`` (any case).

    The output-name check of every command, made before any work so that a typo in a file
    name fails at once rather than after a long run. ``why`` is appended to the message. A
    folder is said to be one (as :func:`check_writable` says), whatever its name.
    """
    p = Path(path)
    if p.is_dir():
        raise FreqscootError(field, str(path), "is a directory; give a file name")
    suffixes = tuple(suffixes)
    if p.suffix.lower() not in suffixes:
        raise FreqscootError(field, str(path), f"must end in {' or '.join(suffixes)}" + (f" {why}" if why else ""))
    return p


def _umask() -> int:
    # No getter exists; set-and-restore is the portable way to read it.
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_open(path: "str | Path", mode: str = "w", *, field: str = "output", **kwargs):
    """Open a temporary file next to ``path``; on success it replaces ``path`` atomically.

    A symbolic link is followed, so the file it points to is replaced and the link kept;
    a replaced file keeps its permissions, a new one gets the usual ``0o666 & ~umask``.
    A target that exists but is not a regular file (``/dev/stdout``, a named pipe, a
    device) cannot be replaced and is not: it is written directly. A directory that cannot
    be created or written raises :class:`FreqscootError` naming ``field``.
    """
    try:
        st = os.stat(path)                                  # follows links
    except OSError:                                         # missing, or a parent is not a directory
        st = None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise FreqscootError(field, str(path), "is a directory; give a file name")
    if st is not None and not stat.S_ISREG(st.st_mode):
        with open(path, mode, **kwargs) as fh:
            yield fh
        return
    given = path
    path = Path(os.path.realpath(path))
    perms = stat.S_IMODE(st.st_mode) if st is not None else 0o666 & ~_umask()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _not_writable(field, given, path.parent, exc) from None
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
        os.chmod(tmp, perms)                                # mkstemp makes 0o600
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text(path: "str | Path", text: str, *, field: str = "output") -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8); errors name ``field``."""
    with atomic_open(path, "w", encoding="utf-8", newline="", field=field) as fh:
        fh.write(text)
    return Path(path)

"""File output: atomic files, and output directories that hold one whole run.

A file is written to a temporary file beside it and renamed over it
(:func:`atomic_write_bytes`): a reader never sees a half-written file.

A directory that ffdock writes into holds a marker, ``.ffdock`` (JSON: the version,
the names of the files ffdock wrote there and, when the writer says, the source of the
run, :func:`mark`, :func:`source_of`). :func:`output_directory` owns such a directory
``D`` for one run:

- an existing ``D`` holding a file that its marker does not list (or any file, if it
  has no marker) is refused with an :class:`~ffdock.errors.InputError`, before
  anything is written: ``--out .`` in a working directory loses nothing;
- the run writes everything into a new temporary directory beside ``D``
  (``.<D's name>.ffdock-new-<pid>-<random>``) and, once everything is written,
  exchanges it with ``D`` in one step (Linux ``renameat2(..., RENAME_EXCHANGE)``), then
  removes the previous run's files. Whenever the process is killed, ``D`` holds either
  the previous run's complete outputs or the new run's. A Ctrl-C (SIGINT) that comes
  while the new run is put in place waits until it is, so that its ``KeyboardInterrupt``
  is raised either before the exchange (``D`` as it was) or after it (the new run in
  place, and the caller told).
- Where the exchange is not available (another system, or a file system that refuses
  it), ``D`` is renamed to ``.<D's name>.ffdock-old-<pid>-<random>`` and the new
  directory to ``D``: two renames, between which ``D`` does not exist. A process killed
  in that window leaves the previous run complete under the ``-old-`` name, and the
  next run puts it back as ``D`` before it starts.
- Each run first removes what a killed run left beside ``D`` (the temporary
  directories of processes that no longer exist).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import re
import secrets
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

from ._version import __version__
from .errors import InputError, show

__all__ = [
    "MARKER",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_owned",
    "exchange",
    "json_default",
    "mark",
    "output_directory",
    "same_array",
    "source_of",
]

#: The marker file of a directory that ffdock wrote.
MARKER = ".ffdock"


def atomic_write_bytes(path: str | Path, payload: bytes) -> Path:
    """Write ``payload`` to a temporary file beside ``path``, then rename it over ``path``.

    The rename is atomic on POSIX file systems, so ``path`` holds either its old
    content or the complete new one, also if the process is killed meanwhile.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it 0600; give it a normal file's mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


# --------------------------------------------------------------------------- the marker


def _marker(directory: Path) -> dict | None:
    """The marker of ``directory`` as a JSON object, or None if it has no (readable) marker."""
    try:
        data = json.loads((directory / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _marked(directory: Path) -> list[str] | None:
    """The files the marker of ``directory`` lists, or None if it has no (readable) marker."""
    files = (_marker(directory) or {}).get("files")
    return [f for f in files if isinstance(f, str)] if isinstance(files, list) else None


def source_of(directory: str | Path) -> object:
    """The source of the run in ``directory`` as its marker records it (:func:`mark`), or None.

    ``ffdock dock`` records ``{"builtin": name}`` for a shipped scenario and
    ``{"file": path}`` (absolute) for a scenario file; a directory that
    :meth:`ffdock.result.Result.save` alone wrote records none.
    """
    return (_marker(Path(directory)) or {}).get("source")


def mark(directory: str | Path, names: Iterable[str], *, source: object = None) -> Path:
    """Record in ``directory``'s marker that ffdock writes the files ``names`` there.

    The names are added to those already listed; the marker is written before the
    files it names (atomically), so a file ffdock wrote is never unlisted. ``source``
    (a JSON value: what the run was made from, :func:`source_of`) replaces the one
    recorded; None keeps it.
    """
    directory = Path(directory)
    data = _marker(directory) or {}
    listed = _marked(directory) or []
    files = sorted({*listed, *names})
    source = data.get("source") if source is None else source
    if files == sorted(listed) and source == data.get("source") and (directory / MARKER).is_file():
        return directory / MARKER
    data = {"written_by": "ffdock", "version": __version__, "files": files}
    if source is not None:
        data["source"] = source
    return atomic_write_text(directory / MARKER, json.dumps(data, indent=1) + "\n")


def check_owned(directory: str | Path, where: str = "--out") -> None:
    """Refuse a directory that holds files ffdock did not write there.

    Accepted: a path that does not exist, an empty directory, or one whose marker
    lists every file in it.

    Raises
    ------
    InputError
        ``"<where>: <dir> holds '<name>', which ffdock did not write; expected ..."``.
    """
    directory = Path(directory)
    accepted = (
        "expected a new or empty directory, or one that ffdock wrote (its .ffdock lists its files)"
    )
    try:
        if not directory.exists():
            return
        if not directory.is_dir():
            raise InputError(where, f"{directory} is not a directory", "expected a directory")
        here = Path.cwd().resolve()
        if directory.resolve() in (here, *here.parents):  # replaced whole, it would take the cwd
            raise InputError(
                where,
                f"{directory} is the working directory or holds it",
                "expected a directory of its own for ffdock's outputs, e.g. results/run",
            )
        names = sorted(p.name for p in directory.iterdir())
    except OSError as exc:
        raise InputError(where, f"{show(str(directory))} is not usable ({exc})", accepted) from None
    if not names:
        return

    def holds(found: list[str]) -> str:
        more = f" and {len(found) - 1} more" if len(found) > 1 else ""
        return f"{directory} holds {show(found[0])}{more}"

    listed = _marked(directory)
    if listed is None:
        raise InputError(
            where, holds(names) + " and no .ffdock marker: ffdock did not write it", accepted
        )
    foreign = [n for n in names if n != MARKER and n not in listed]
    if foreign:
        raise InputError(where, holds(foreign) + ", which ffdock did not write", accepted)


# --------------------------------------------------------------------------- the exchange

_RENAME_EXCHANGE = 2  # linux/fs.h
_AT_FDCWD = -100


def _renameat2():
    """libc's ``renameat2``, or None where there is none (not Linux, an old libc)."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError, TypeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def exchange(a: str | Path, b: str | Path) -> bool:
    """Exchange the two existing paths ``a`` and ``b`` in one atomic step.

    Returns False, having changed nothing, where the system or the file system
    offers no such step (then :func:`output_directory` uses two renames).
    """
    fn = _renameat2()
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), os.fspath(a), None, os.fspath(b))


def _leftover(directory: Path) -> re.Pattern:
    return re.compile(rf"\.{re.escape(directory.name)}\.ffdock-(new|old)-(\d+)-[0-9a-f]+")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _clean_leftovers(directory: Path) -> None:
    """Remove what killed runs left beside ``directory``; put back a previous run caught between
    the two renames of the fallback."""
    pattern = _leftover(directory)
    found = []
    for path in directory.parent.iterdir():
        m = pattern.fullmatch(path.name)
        if m and not _alive(int(m[2])):
            found.append((m[1], path))
    olds = [path for kind, path in found if kind == "old"]
    if olds and not directory.exists():
        os.rename(olds[0], directory)
        olds = olds[1:]
    for kind, path in found:
        if kind == "new" or path in olds:
            shutil.rmtree(path, ignore_errors=True)


@contextlib.contextmanager
def output_directory(
    directory: str | Path,
    *,
    where: str = "--out",
    source: object = None,
    placed: Callable[[], object] | None = None,
) -> Iterator[Path]:
    """Own ``directory`` for one run (module docstring): yield an empty directory to write into.

    On leaving the block normally, everything written there replaces ``directory``'s
    contents in one step (the files listed in the marker, which is written last, with
    ``source``, :func:`mark`); on an exception (Ctrl-C included) it is removed and
    ``directory`` is left as it was. ``placed()``, if given, is called as soon as the
    new contents are in place, before a Ctrl-C that came meanwhile is raised: the caller
    then knows which run ``directory`` holds.

    Raises
    ------
    InputError
        ``directory`` holds files ffdock did not write (:func:`check_owned`), or its
        parent cannot be written.
    """
    directory = Path(directory)
    check_owned(directory, where)
    parent = directory.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        directory = parent / directory.absolute().name
        _clean_leftovers(directory)
        tag = f"{os.getpid()}-{secrets.token_hex(4)}"
        new = parent / f".{directory.name}.ffdock-new-{tag}"
        new.mkdir()
    except OSError as exc:
        raise InputError(
            where, f"cannot write beside {directory} ({exc})", "expected a writable place"
        ) from None
    try:
        yield new
        os.chmod(new, 0o777 & ~_umask())  # a directory's normal mode, as mkdir gives
        mark(new, [p.name for p in new.iterdir() if p.name != MARKER], source=source)
        _fsync_dir(new)
        old, in_place = None, False
        try:
            with _sigint_held():
                if not directory.exists():
                    os.rename(new, directory)
                elif not exchange(new, directory):  # then `new` holds the previous run
                    old = parent / f".{directory.name}.ffdock-old-{tag}"
                    os.rename(directory, old)
                    os.rename(new, directory)  # between the two renames, `directory` is absent
                in_place = True
                if placed is not None:
                    placed()
        finally:
            if in_place and old is not None:
                shutil.rmtree(old, ignore_errors=True)  # the previous run's
        _fsync_dir(parent)
    finally:
        if new.exists():
            shutil.rmtree(new, ignore_errors=True)


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """A Ctrl-C (SIGINT) during the block is acted on once the block ends: its Python handler
    (``KeyboardInterrupt``'s, or the program's own) is called then. Only the main thread
    has signal handlers; elsewhere, or with no Python handler, nothing is held."""
    import signal
    import threading

    handler = signal.getsignal(signal.SIGINT)
    if not callable(handler) or threading.current_thread() is not threading.main_thread():
        yield
        return
    came = []
    signal.signal(signal.SIGINT, lambda signum, frame: came.append(frame))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, handler)
        if came:
            handler(signal.SIGINT, came[0])


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def same_array(a, b) -> bool:
    """Whether ``b`` is an array of ``a``'s dtype and values (NaN equal to NaN for floats)."""
    import numpy as np

    return (
        isinstance(b, np.ndarray)
        and a.dtype == b.dtype
        and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
    )


def json_default(obj):
    """``json.dumps``'s ``default`` for NumPy's scalars: their Python value; else TypeError."""
    import numpy as np

    if isinstance(obj, np.floating | np.integer):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")

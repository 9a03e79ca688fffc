"""Files written whole or not at all: a temporary file beside the target, then a rename."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import IO, Callable

from .errors import OutputError

__all__ = ["atomic_write", "check_output_path", "check_output_dir", "remove_stale_temporaries"]


def _check_nearest_folder(start: Path, path: Path, what: str) -> None:
    """The nearest existing one of ``start`` and its ancestors must be a writable folder."""
    node = start
    while not node.exists():
        if node == node.parent:
            break
        node = node.parent
    if node.exists() and not node.is_dir():
        raise OutputError(f"{what} {path}: {node} is a file, not a folder")
    if not os.access(node, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {path}: folder {node} is not writable")
    # the permission bits do not tell the whole story (a read-only mount, /proc, root's access to
    # every folder): create and remove a file where the first missing folder or the file would go
    try:
        fd, probe = tempfile.mkstemp(dir=node, prefix=f".{path.name}.p{os.getpid()}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"{what} {path}: cannot create a file in folder {node} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


def check_output_path(path: str | os.PathLike, what: str = "output") -> Path:
    """Check, before any work starts, that a file can be written at ``path``; raise :class:`OutputError` if not.

    ``path`` must not be a directory, no folder on its way may be a file, and the nearest existing
    folder must be writable (missing folders are created only when the file is written). Nothing is
    left behind: a probe file is made and removed in the nearest existing folder.
    """
    path = Path(path)
    if str(path) in ("", "."):
        raise OutputError(f"{what} path {str(path)!r} is empty; give a file name")
    if path.is_dir():
        example = path / ("result" + path.suffix)
        raise OutputError(f"{what} {path} is a directory; give a file name, e.g. {example}")
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{what} {path} exists and is not writable")
    _check_nearest_folder(path.parent, path, what)
    return path


def check_output_dir(path: str | os.PathLike, what: str = "directory") -> Path:
    """Like :func:`check_output_path` for a folder: ``path`` may exist as a folder, never as a file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{what} {path} is a file, not a folder")
    _check_nearest_folder(path, path, what)
    return path


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files an interrupted write of ``path`` left beside it; return them.

    Those are ``.NAME.*.tmp`` (from :func:`atomic_write`) and ``.NAME.*.part`` (from the recorder).
    A temporary whose name carries the id of a process that is still running is kept: that process
    may be writing it.
    """
    path = Path(path)
    if not path.parent.is_dir():
        return []
    removed = []
    for pattern in (f".{path.name}.*.tmp", f".{path.name}.*.part"):
        for tmp in path.parent.glob(pattern):
            if _writer_alive(tmp, path.name):
                continue
            try:
                tmp.unlink()
            except FileNotFoundError:
                continue
            removed.append(tmp)
    return removed


def _writer_alive(tmp: Path, name: str) -> bool:
    # atomic_write names its temporaries ".NAME.pPID.XXXX.tmp"
    middle = tmp.name[len(name) + 2:]
    if not middle.startswith("p"):
        return False
    pid_text = middle[1:].split(".", 1)[0]
    if not pid_text.isdigit():
        return False
    pid = int(pid_text)
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _umask() -> int:
    """The process's umask: read from ``/proc`` where there is one (setting it to read it back would
    change it for a moment for every thread), else set and put back."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _new_file_mode(path: Path) -> int:
    """The mode writing ``path`` in place would leave: an existing file's own, else 0o666 less the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        return 0o666 & ~_umask()


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], object]) -> Path:
    """Call ``write(fh)`` on a temporary file in ``path``'s folder, then rename it onto ``path``.

    The folder is created. On any error the temporary file is removed and ``path`` is untouched, so
    an interrupted run never leaves a half-written file where a complete one is expected. The file
    gets the mode writing it in place would leave: an existing file keeps its mode, a new one gets
    ``0o666`` less the process's umask (``mkstemp`` makes its temporary ``0o600`` whatever the umask).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.p{os.getpid()}.", suffix=".tmp")
    except OSError as exc:  # named by the user's path, not the temporary's
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        os.fchmod(fd, _new_file_mode(path))
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path

"""Files Blender writes before we use them: renders and screenshots to send, exports to publish."""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def written_bytes(write: Callable[[str], Any], suffix: str, prefix: str) -> tuple[bytes, Any]:
    """Call write(path) on a fresh temporary path, return (the file's bytes, what write
    returned); the file is removed in every case. Blender's render and screenshot operators
    only write files, and in background mode a render result's pixels are not readable."""
    fd, path = tempfile.mkstemp(suffix=suffix, prefix=prefix)
    os.close(fd)
    try:
        status = write(path)
        with open(path, "rb") as f:
            return f.read(), status
    finally:
        try:
            os.remove(path)
        except OSError:
            pass


@contextmanager
def staged(path: Path) -> Iterator[Path]:
    """A temporary path to write `path` through, published over it only when checked.

    The temporary file sits in a fresh folder made in path's own directory (mkdtemp: an
    unpredictable name, created exclusively, mode 0700, so no other user can plant a file or a
    symlink inside it); the file itself is created there with O_EXCL | O_NOFOLLOW, 0600. The
    caller has its writer write the yielded path, then calls `publish`, which renames it over
    `path` only if it is still a regular file of ours, with one link (a symlink, a hard link or
    a file of someone else's is refused). The folder is removed in every case. On Windows
    the mode bits, O_NOFOLLOW and the owner check do not apply (see _NOFOLLOW).
    """
    folder = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        tmp = folder / path.name
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o600))
        yield tmp
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def publish(tmp: Path, path: Path) -> None:
    """Rename tmp over path (atomic: a reader never sees a half-written file), after checking
    that tmp is a plain file owned by us with a single link; OSError otherwise."""
    st = os.lstat(tmp)
    ours = _EUID is None or st.st_uid == _EUID()
    if not stat.S_ISREG(st.st_mode) or not ours or st.st_nlink != 1:
        raise OSError(f"{tmp} is no longer the plain file written for {path.name}")
    os.chmod(tmp, 0o666 & ~_UMASK)  # what a plain open() would have given the file
    os.replace(tmp, path)


def _read_umask() -> int:
    mask = os.umask(0o022)  # the only way to read it; done once, at import, before threads
    os.umask(mask)
    return mask


_UMASK = _read_umask()
#: POSIX only: Windows has neither O_NOFOLLOW nor user ids in stat results (its files'
#: owners are ACLs, inherited there from the folder); the checks that need them are skipped
#: and the rest (a fresh folder, O_EXCL, a regular file with one link) stand.
_NOFOLLOW: int = getattr(os, "O_NOFOLLOW", 0)
_EUID: Callable[[], int] | None = getattr(os, "geteuid", None)

"""The headless bridge's journal: the scene saved after every completed change, in generations.

`save` writes a fresh file under an unpredictable name in the journal's own (0700) folder,
flushes it to disk (fsync of the file, then of the folder), and only then renames it into
place, after shifting the older generations down: `NAME.blend` is the newest, `NAME.1.blend`
the one before, up to `GENERATIONS` of them. A crash (or a full disk) in the middle of a save
therefore leaves every earlier generation intact.

`restore` opens the newest generation that reads back; a generation that does not (truncated,
overwritten, "Missing DNA block") is moved aside as `NAME.<gen>.damaged-<time>.blend`, never
deleted (it is the user's scene), and the next older one is tried. What was restored, from
which file and saved when, is returned (`Restored`) and travels to the server in the ready
file, which says it in the result of the call that met the crash.

The file helpers (`generations`, `sessions`, `prune`, `looks_complete`) need no Blender: the
server uses them to find the previous session's journal (`serve --restore`) and to prune old
ones. Files are 0600 and the folder 0700: a scene is the user's data, not other local users'.
"""

from __future__ import annotations

import logging
import os
import secrets
import stat
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

log = logging.getLogger(__name__)

GENERATIONS = 3  # journal files kept per session: the newest and the two before it
KEEP_SESSIONS = 5  # previous sessions' journals kept by `prune` (the newest ones)
MAX_AGE_DAYS = 14.0  # older journals (and damaged files) are pruned whatever their rank
DAMAGED = ".damaged-"
#: The scene property that carries a checkpoint's token inside its .blend, set only while it
#: is saved: it pairs the file with its change log (change_log.py), whatever its name is now.
TOKEN_PROPERTY = "bp_journal_token"
_TAIL = 64  # bytes at the end of a .blend where its ENDB block header must be


@dataclass
class Restored:
    """What `restore` reopened: objects (-1: nothing), from which file, saved when (epoch s)."""

    objects: int = -1
    path: str | None = None
    generation: int | None = None  # 0 = the newest save, 1 = the one before, ...
    saved_at: float | None = None
    damaged: list[str] = field(default_factory=list)  # files moved aside, new names
    token: str | None = None  # the checkpoint's token: its change log follows it
    replayed: int = 0  # changes replayed from the change logs after the checkpoint
    logged: int = 0  # changes the logs held (replayed + the one that failed + any after it)
    replay_error: str | None = None  # why replaying stopped early (None: all replayed)
    complete: bool = False  # as after the last completed change (the newest log replayed)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def generation_path(path: Path, gen: int) -> Path:
    """NAME.blend for generation 0, NAME.<gen>.blend for the older ones."""
    return path if gen == 0 else path.with_name(f"{path.stem}.{gen}{path.suffix}")


def generations(path: Path) -> list[Path]:
    """The generations of journal `path` that exist, newest first."""
    return [p for g in range(GENERATIONS) if (p := generation_path(path, g)).exists()]


def private_dir(folder: Path) -> Path:
    """Make folder (and parents) and set it to 0700: only this user may list or plant files."""
    folder.mkdir(parents=True, exist_ok=True)
    os.chmod(folder, 0o700)
    return folder


def looks_complete(path: Path) -> bool:
    """Cheap check that a file is a whole uncompressed .blend: BLENDER magic at the start, the
    ENDB block header near the end (a truncated file has no ENDB: Blender's "Missing DNA")."""
    try:
        with open(path, "rb") as f:
            if f.read(7) != b"BLENDER":
                return False
            size = os.fstat(f.fileno()).st_size
            f.seek(max(0, size - _TAIL))
            return b"ENDB" in f.read(_TAIL)
    except OSError:
        return False


def fsync_dir(folder: Path) -> None:
    """Make a folder's entries (a new or renamed file) durable."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def save(path: Path, token: str | None = None, before_rename: Any = None) -> None:
    """Save the current scene as the newest generation of `path` (copy=True: the session keeps
    no filepath). Write, fsync, shift the older generations, rename; 0600 throughout.

    token: carried inside the file (TOKEN_PROPERTY on the scene, removed again once written),
    naming the change log that follows this checkpoint. before_rename: called once the file
    is durable, before it replaces the newest generation (the host closes the previous log
    there with a record naming this token)."""
    import bpy

    folder = private_dir(path.parent)
    # Unpredictable, in a folder nobody else can write: no planted file or symlink to follow.
    tmp = folder / f".{path.stem}.{secrets.token_hex(8)}.tmp.blend"
    scene = bpy.context.scene if token is not None else None
    # The view layer as the scene is now (calls skip the evaluation that used to sync it).
    bpy.context.view_layer.update()
    try:
        if scene is not None:
            scene[TOKEN_PROPERTY] = token
        try:
            bpy.ops.wm.save_as_mainfile(
                filepath=str(tmp), copy=True, check_existing=False, compress=False
            )
        finally:
            if scene is not None and TOKEN_PROPERTY in scene:
                del scene[TOKEN_PROPERTY]
        fd = os.open(tmp, os.O_RDONLY | os.O_NOFOLLOW)
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise OSError(f"{tmp} is not a regular file")
            os.fchmod(fd, 0o600)
            os.fsync(fd)
        finally:
            os.close(fd)
        if not looks_complete(tmp):
            raise OSError(f"Blender wrote an incomplete journal file {tmp}")
        if before_rename is not None:
            before_rename()
        for gen in range(GENERATIONS - 1, 0, -1):  # oldest first: each rename is atomic
            older = generation_path(path, gen - 1)
            if older.exists():
                os.replace(older, generation_path(path, gen))
        os.replace(tmp, path)
        fsync_dir(folder)
    finally:
        tmp.unlink(missing_ok=True)


def set_aside(path: Path, gen: int) -> Path:
    """Move a damaged generation out of the way (kept for the user, never deleted)."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    aside = path.with_name(f"{path.stem}.{gen}{DAMAGED}{stamp}-{secrets.token_hex(2)}.blend")
    os.replace(generation_path(path, gen), aside)
    log.warning("journal %s is damaged: moved aside to %s", generation_path(path, gen), aside)
    return aside


def set_aside_file(path: Path) -> Path:
    """Move any other journal file (a change log) aside: NAME.damaged-<time>.<suffix>."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    aside = path.with_name(f"{path.stem}{DAMAGED}{stamp}-{secrets.token_hex(2)}{path.suffix}")
    os.replace(path, aside)
    return aside


def restore(path: Path) -> Restored:
    """Reopen the newest generation of `path` that reads back; damaged ones are moved aside.

    Returns Restored(objects=-1) when no generation exists or none could be read (then the
    caller starts from an empty scene: a damaged journal never stops the bridge starting).
    """
    import bpy

    result = Restored()
    for gen in range(GENERATIONS):
        candidate = generation_path(path, gen)
        if not candidate.exists():
            continue
        if looks_complete(candidate):
            try:
                bpy.ops.wm.open_mainfile(filepath=str(candidate), load_ui=False)
            except RuntimeError as exc:  # "Missing DNA block" and other read failures
                log.warning("cannot open journal %s: %s", candidate, exc)
            else:
                result.token = _take_token(bpy)
                result.objects = len(bpy.context.scene.objects)
                result.path, result.generation = str(candidate), gen
                result.saved_at = candidate.stat().st_mtime
                log.info("restored %d object(s) from %s", result.objects, candidate)
                if gen:  # make the good one the newest again, so later saves build on it
                    os.replace(candidate, path)
                    result.path = str(path)
                return result
        result.damaged.append(str(set_aside(path, gen)))
    return result


def _take_token(bpy: Any) -> str | None:
    """The checkpoint token a restored file carries, removed from its scene (it was never
    part of the user's scene: set only while the file was written)."""
    token = None
    for scene in bpy.data.scenes:
        if TOKEN_PROPERTY in scene:
            token = str(scene[TOKEN_PROPERTY])
            del scene[TOKEN_PROPERTY]
    return token


# --- the server's side: previous sessions, pruning (no Blender needed) ---------------------


def owner_alive(head: Path) -> bool:
    """Whether the process named in a journal's name (`session-PID-ID.blend`) still runs: its
    journal belongs to a live session (another server, a batch worker), not an earlier one."""
    try:
        pid = int(head.name.split("-")[1])
    except (IndexError, ValueError):
        return False
    if pid <= 0:  # 0 and negatives name process groups, never a session
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # it exists, as another user's process
    return True


def sessions(folder: Path, exclude: Path | None = None) -> list[Path]:
    """The newest generation file of every earlier session's journal in folder, newest first:
    the journals of processes still running (this one included) are not earlier sessions."""
    if not folder.is_dir():
        return []
    found = [
        p
        for p in folder.glob("session-*.blend")
        # NAME.blend, not NAME.1.blend; never a live session's
        if p.name.count(".") == 1 and p != exclude and not owner_alive(p)
    ]
    return sorted(found, key=lambda p: p.stat().st_mtime, reverse=True)


def newest_readable(folder: Path, exclude: Path | None = None) -> Path | None:
    """The most recent generation file, of any previous session, that looks complete."""
    for head in sessions(folder, exclude):
        for p in generations(head):
            if looks_complete(p):
                return p
    return None


def prune(
    folder: Path,
    keep: int = KEEP_SESSIONS,
    max_age_days: float = MAX_AGE_DAYS,
    exclude: Path | None = None,
    now: float | None = None,
) -> list[Path]:
    """Delete the journals of all but the `keep` newest earlier sessions, and any older than
    max_age_days (damaged files moved aside included, by their own age), and temporary files
    of saves an hour old; never `exclude`'s nor a live session's. Returns the files deleted."""
    if not folder.is_dir():
        return []
    now = time.time() if now is None else now
    cutoff = now - max_age_days * 86400
    protected = {p.name for p in generations(exclude)} if exclude else set()
    heads = sessions(folder, exclude)
    doomed: list[Path] = []
    for rank, head in enumerate(heads):
        if rank >= keep or head.stat().st_mtime < cutoff:
            doomed += [p for p in folder.glob(f"{head.stem}.*") if p.name not in protected]
    for p in folder.glob(f"session-*{DAMAGED}*"):
        if p.stat().st_mtime < cutoff and p not in doomed:
            doomed.append(p)
    # Half-written saves (`.NAME.<random>.tmp.blend`, Blender's `...@`) of a process that died
    # mid-save: an hour old is long past any save still under way.
    doomed += [p for p in folder.glob(".session-*") if p.stat().st_mtime < now - 3600]
    for p in doomed:
        p.unlink(missing_ok=True)
    return doomed

"""Zarr result stores: written atomically, opened with a clear error when broken or foreign.

Every store carries consolidated metadata, so that a plain ``xarray.open_zarr(path)`` opens it
without a warning and without listing the directory (Snakemake's ``.snakemake_timestamp``
marker inside a ``directory()`` output is then never looked at).  Zarr 3 writes the
consolidated members sorted by name, so plain ``open_zarr`` gives the variables in alphabetical
order; :func:`open_result` gives them in the order they were written (the ``ORDER`` attribute).

Safety (docs/reliability.md):

* a write never replaces what is not a bearstudy result (:func:`check_target`): a user's folder
  or file at the path is refused before anything runs, and nothing of it is touched; nor a result
  that holds what its writer did not write (a user's notes, a nested store:
  :func:`foreign_contents`), and no result or file is written inside a result;
* Ctrl-C while a store is written is held back until zarr's asyncio writes are done, and the
  store is then dropped, not moved in (:class:`Interrupted`): no temporary, no asyncio noise;
* a store is written under a temporary name beside the path, its chunk manifest (the size and
  CRC-32 of every file) and the marker attribute last, and only then moved into place; a store
  that lost or cut a file since reads as corrupt (:func:`open_result`);
* every ``OSError`` of a write (read-only file system, full disk, ...) becomes one
  :class:`WriteError` naming the path, and leaves nothing behind;
* what killed writers left (temporaries, a previous result moved aside between the two renames of
  a replacement) is swept, or put back, by the next write or open of the same path.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import json
import os
import re
import shutil
import tempfile
import uuid
import warnings
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # xarray is imported where a store is read (the check of a target needs none)
    import xarray as xr

MARKER = "bearstudy_version"  # attribute every complete bearstudy store carries
ORDER = "bearstudy_variables"  # the data variables in the order they were written
MANIFEST = "bearstudy_manifest"  # file (relative path) -> [size in bytes, CRC-32], root zarr.json aside


class ResultError(OSError):
    """A path does not hold a complete bearstudy result."""


class OutputError(ResultError):
    """A path cannot take a result: it holds something else, or cannot be written (checked before
    a run starts)."""


class WriteError(ResultError):
    """Writing a result failed (an OSError: full disk, read-only file system, ...); nothing was
    left behind."""


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__ if exc.errno else str(exc) or type(exc).__name__


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, ours: Callable[[Path], bool] | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write a file to; it is moved into place only
    when the block finishes, so a reader never sees a half-written file.  Refused (OutputError,
    before anything is written): a path inside a bearstudy result, a folder, and, where ``ours``
    is given, an existing file that ``ours`` does not recognise as one of ours (a user's file).
    An OSError of the write names ``path``, not its temporary (WriteError)."""
    path = Path(path)
    raw = os.fspath(path)
    if not raw.strip() or path.name in ("", ".", ".."):
        raise OutputError(f"{raw!r} is invalid as an output path: allowed is a path that names a file")
    check_not_inside_result(path)
    if path.is_dir() or path.is_symlink():
        what = "a symbolic link" if path.is_symlink() else "a folder"
        raise OutputError(f"{path}: exists and is {what}: refusing to replace it with a file (choose "
                          "another path)")
    if ours is not None and os.path.lexists(path) and not ours(path):
        raise OutputError(f"{path}: exists and was not written by bearstudy: refusing to replace it "
                          "(remove it or choose another output path)")
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{path.suffix}")
    try:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise WriteError(f"{path}: cannot write there: {_why(exc)}") from None
        yield tmp
        try:
            os.replace(tmp, path)
        except OSError as exc:
            raise WriteError(f"{path}: could not write it: {_why(exc)}; nothing was written") from None
    except ResultError:
        raise
    except OSError as exc:  # the write into the temporary: name the target, not the temporary
        raise WriteError(f"{path}: could not write it: {_why(exc)}; nothing was written") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


#: the PNG 'Software' text of every figure bearstudy writes: a figure of ours may be replaced
FIGURE_SOFTWARE = "bearstudy"


def figure_metadata() -> dict[str, str]:
    """The PNG metadata to write a figure with (``fig.savefig(..., metadata=figure_metadata())``)."""
    from importlib.metadata import version

    return {"Software": f"{FIGURE_SOFTWARE} {version('bearstudy')}"}


def is_figure(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a PNG that bearstudy wrote (its 'Software' text chunk, near the start)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(1 << 16)
    except OSError:
        return False
    return head.startswith(b"\x89PNG") and b"Software\x00" + FIGURE_SOFTWARE.encode() in head


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def _leftovers(path: Path, kind: str) -> Iterator[tuple[Path, int]]:
    """(leftover, writer's pid) for ``.NAME.<kind>-<pid>-...`` beside ``path``; the name is
    matched literally (``glob.escape``: a store may be called ``r[0].zarr``)."""
    prefix = f".{path.name}.{kind}-"
    for item in path.parent.glob(glob.escape(prefix) + "*"):
        pid = re.match(r"(\d+)(?:[-.]|$)", item.name[len(prefix):])
        if pid:
            yield item, int(pid.group(1))


def _remove(item: Path) -> None:
    if item.is_dir() and not item.is_symlink():
        shutil.rmtree(item, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            item.unlink()


def _restore(path: Path) -> Path | None:
    """A writer killed between the two renames of a replacement left no store at ``path`` and
    the previous result under ``.NAME.old-<pid>-...``: put it back."""
    if os.path.lexists(path):
        return None
    for old, pid in sorted(_leftovers(path, "old")):
        if pid != os.getpid() and not _alive(pid):
            with contextlib.suppress(OSError):
                os.rename(old, path)
                return old
    return None


def sweep_stale(path: Path) -> list[Path]:
    """Clean up what killed writers of ``path`` left (their process is gone): remove their
    temporaries, and put a previous result they had moved aside back in place when ``path`` is
    missing (else remove it: the replacement was complete).  Returns what was removed."""
    path = Path(path)
    _restore(path)
    removed = []
    for kind in ("tmp", "old"):
        for item, pid in _leftovers(path, kind):
            if pid != os.getpid() and not _alive(pid):
                _remove(item)
                removed.append(item)
    return removed


# ---------------------------------------------------------------------------- the target
def _root_attrs(path: Path) -> dict | None:
    """The root attributes of a zarr 3 store at ``path``, or None when it is none."""
    try:
        meta = json.loads((path / "zarr.json").read_text())
    except (OSError, ValueError):
        return None
    attrs = meta.get("attributes") if isinstance(meta, dict) else None
    return attrs if isinstance(attrs, dict) else None


def is_result(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a bearstudy result store (complete or not): a folder, not a link,
    whose root zarr.json carries the marker attribute.  Only such a path may be replaced."""
    path = Path(path)
    if path.is_symlink() or not path.is_dir():
        return False
    attrs = _root_attrs(path)
    return attrs is not None and MARKER in attrs


def enclosing_result(path: str | os.PathLike) -> Path | None:
    """The bearstudy result that ``path`` lies inside (a folder above it), or None."""
    for parent in Path(os.path.abspath(path)).parents:
        if is_result(parent):
            return parent
    return None


def check_not_inside_result(path: str | os.PathLike) -> None:
    """Refuse (OutputError) a path inside a bearstudy result: replacing that result later would
    delete it, and it would make the result's contents not all ours."""
    outer = enclosing_result(path)
    if outer is not None:
        raise OutputError(f"{path}: is inside the bearstudy result {outer}: refusing to write there "
                          "(a result is never written inside another; choose a path outside it)")


#: files a bearstudy store may hold besides those of its manifest: its root metadata, and the
#: marker Snakemake puts in a directory() output
OWN_EXTRA = ("zarr.json", ".snakemake_timestamp")


def foreign_contents(path: str | os.PathLike) -> list[str]:
    """What a bearstudy result at ``path`` holds that its writer did not write (a user's notes, a
    nested store, a link): the files outside its manifest.  A store without a manifest (corrupt,
    or from before round 2) may hold zarr metadata and chunks only (``zarr.json``, ``c/...``),
    and no nested bearstudy result."""
    path = Path(path)
    attrs = _root_attrs(path) or {}
    manifest = attrs.get(MANIFEST)
    known = set(manifest) if isinstance(manifest, dict) else None
    out = []
    for item in sorted(path.rglob("*")):
        rel = item.relative_to(path).as_posix()
        if item.is_symlink():
            out.append(rel)
        elif item.is_dir():
            if is_result(item):
                out.append(rel + "/")
        elif rel in OWN_EXTRA:
            continue
        elif known is not None:
            if rel not in known:
                out.append(rel)
        elif item.name != "zarr.json" and "c" not in rel.split("/")[:-1]:
            out.append(rel)
    return out


def _check_all_ours(path: Path) -> None:
    extra = foreign_contents(path)
    if extra:
        shown = ", ".join(extra[:3]) + (f" and {len(extra) - 3} more" if len(extra) > 3 else "")
        raise OutputError(f"{path}: a bearstudy result that holds what it did not write ({shown}): "
                          "refusing to replace it (move those out, or remove the result)")


def check_target(path: str | os.PathLike) -> Path:
    """Check, before a run, that a result can be written to ``path``: it names a store (not '.'
    or '..'), it is free or holds a bearstudy result (never a user's folder or file: OutputError,
    nothing touched), and the nearest existing folder above it takes a new entry of the
    temporary's name.  Returns the path."""
    raw = os.fspath(path)
    path = Path(path)
    if not raw.strip() or path.name in ("", ".", ".."):
        raise OutputError(f"{raw!r} is invalid as an output path: allowed is a path that names a "
                          "new store or an existing bearstudy result, e.g. run.zarr")
    _restore(path)  # a dead writer's previous result, moved aside: back in place first
    if os.path.lexists(path) and not is_result(path):
        what = ("a symbolic link" if path.is_symlink() else "a folder" if path.is_dir()
                else "a file")
        raise OutputError(f"{path}: exists and is {what}, not a bearstudy result: refusing to "
                          "replace it (remove it or choose another output path)")
    check_not_inside_result(path)  # never a result inside a result
    if os.path.lexists(path):
        _check_all_ours(path)  # a user's notes or a nested store inside it: refused, untouched
    parent = path.parent
    while not parent.exists():
        if os.path.lexists(parent):  # a dangling link
            raise OutputError(f"{path}: cannot write there: {parent} is a broken link")
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{path}: cannot write there: {parent} is not a folder")
    try:  # a probe of the temporary's name: permissions, read-only file systems, name length
        probe = tempfile.mkdtemp(prefix=f".{path.name}.tmp-{os.getpid()}-", dir=parent)
        os.rmdir(probe)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write there: {_why(exc)}") from None
    return path


# ---------------------------------------------------------------------------- write and open
def _crc(path: Path) -> int:
    crc = 0
    with open(path, "rb") as fh:
        while block := fh.read(1 << 22):
            crc = zlib.crc32(block, crc)
    return crc


def _manifest(root: Path) -> dict[str, list[int]]:
    """Every file of the store below ``root`` but its root zarr.json: [size, CRC-32]."""
    out = {}
    for item in sorted(root.rglob("*")):
        rel = item.relative_to(root).as_posix()
        if item.is_file() and rel != "zarr.json":
            out[rel] = [item.stat().st_size, _crc(item)]
    return out


def write_result(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to the zarr store ``path``: first under a temporary name beside it, then moved
    into place, so that an interrupted write never leaves a store that reads as complete.  The
    chunk manifest and the marker attribute that :func:`open_result` checks are written last, so
    even the temporary reads as incomplete until the data is all there.  A path that holds
    anything but a bearstudy result is refused (OutputError); an OSError of the write raises
    WriteError, naming the path, with nothing left behind."""
    with _sigint_deferred() as caught:
        written = _write_result(ds, path, caught)
    return written


WRITTEN: list[Path] = []
"""The stores this process has put in place, appended inside the Ctrl-C deferral (before the
handler is back), so that a Ctrl-C at any later moment is reported as coming after the write: the
command line clears it when a command starts."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C came while a result was written; the message says whether it was (the write is
    finished or undone, never left half-way)."""


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[list[int]]:
    """Hold Ctrl-C (SIGINT) back while a store is written: zarr 3 writes through an asyncio loop
    in another thread, and a KeyboardInterrupt raised in the middle of it left pending tasks
    ('Task was destroyed but it is pending!', 'Event loop is closed') and a temporary.  The write
    checks the list this yields before it moves the store into place, and gives up cleanly
    (Interrupted, nothing written, the temporary removed) when a Ctrl-C came.  In a thread other
    than the main one signals cannot be handled: nothing changes there."""
    import signal
    import threading

    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous in (signal.SIG_IGN, None):  # Ctrl-C is ignored anyway (a background job)
        yield caught
        return
    signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield caught
    finally:
        signal.signal(signal.SIGINT, previous)


def _write_result(ds: xr.Dataset, path: str | os.PathLike, caught: list[int]) -> Path:
    import zarr

    path = check_target(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    made = [d for d in (path.parent, *path.parent.parents) if not d.exists()]  # removed on failure
    done = False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        sweep_stale(path)
        body = ds.copy(deep=False)
        marker = body.attrs.pop(MARKER, "unknown")
        body.attrs.pop(MANIFEST, None)
        body.attrs[ORDER] = " ".join(map(str, body.data_vars))
        with warnings.catch_warnings():  # "consolidated metadata is not part of the zarr 3 spec"
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            body.to_zarr(tmp, mode="w", consolidated=False)
            zarr.open_group(tmp, mode="r+").attrs.update({MANIFEST: _manifest(tmp), MARKER: marker})
            zarr.consolidate_metadata(tmp)  # last: the marker is in it
        if caught:  # Ctrl-C while the store was written: it is not moved in (finally removes it)
            raise Interrupted(f"interrupted (Ctrl-C) while writing {path}: nothing was written"
                              + (" (the previous result there is intact)" if os.path.lexists(path)
                                 else ""))
        if os.path.lexists(path):
            if not is_result(path):  # appeared while this ran
                raise OutputError(f"{path}: exists and is not a bearstudy result: refusing to "
                                  "replace it (remove it or choose another output path)")
            _check_all_ours(path)  # something put inside it while this ran
            old = path.with_name(f".{path.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}")
            os.replace(path, old)
            try:
                os.replace(tmp, path)  # SIGKILL before this line: the next write or open restores old
            except BaseException:  # an error or Ctrl-C in between: the previous result goes back now
                os.replace(old, path)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
        done = True
        WRITTEN.append(path)
    except ResultError:
        raise
    except OSError as exc:
        if exc.errno == errno.ENOTEMPTY and path.exists():
            raise WriteError(f"{path}: another writer put a result there first") from None
        raise WriteError(f"{path}: could not write the result: {_why(exc)}; nothing was "
                         "written") from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        for folder in made if not done else ():  # the folders this write made, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
    if caught:  # Ctrl-C during the two renames: the new result is in place
        raise Interrupted(f"interrupted (Ctrl-C) after {path} was written")
    return path


def _check_manifest(path: Path, manifest: object, verify: bool) -> None:
    if manifest is None:
        raise ResultError(f"{path}: a corrupt bearstudy store: its manifest ('{MANIFEST}', the size and "
                          "checksum of each file) is missing")
    if not isinstance(manifest, dict):
        raise ResultError(f"{path}: a corrupt bearstudy store: its manifest is "
                          f"{type(manifest).__name__}, not a mapping of file to [size, CRC-32]")
    for rel, entry in manifest.items():
        if (not isinstance(entry, list) or len(entry) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) for v in entry)):
            raise ResultError(f"{path}: a corrupt bearstudy store: its manifest entry for {rel} is "
                              f"{entry!r}, not [size, CRC-32]")
        size, crc = entry
        item = path / rel
        try:
            actual = item.stat().st_size
        except OSError:
            raise ResultError(f"{path}: a corrupt bearstudy store: {rel} is missing") from None
        if actual != size:
            raise ResultError(f"{path}: a corrupt bearstudy store: {rel} has {actual} bytes, "
                              f"{size} were written")
        if verify and _crc(item) != crc:
            raise ResultError(f"{path}: a corrupt bearstudy store: {rel} does not match its "
                              "checksum")


def open_result(path: str | os.PathLike, load: bool = True, verify: bool | None = None) -> xr.Dataset:
    """Open a bearstudy zarr store; a missing, truncated, corrupt or foreign store raises
    ResultError.  Every file of the store's manifest must be there with its size; ``verify``
    (default: ``load``) also checks each file's checksum."""
    import xarray as xr

    path = Path(path)
    verify = load if verify is None else verify
    if not path.exists():
        _restore(path)
    if not path.exists():
        raise ResultError(f"{path}: no such result store")
    if not path.is_dir():
        raise ResultError(f"{path}: not a zarr store (a file, not a folder)")
    try:
        try:
            ds = xr.open_zarr(path, consolidated=True)
        except Exception:  # a store from before stores were consolidated
            with warnings.catch_warnings():  # snakemake's timestamp file inside a directory() output
                warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
                ds = xr.open_zarr(path, consolidated=False)
    except Exception as exc:  # zarr/xarray raise many kinds here; the user needs one message
        raise ResultError(f"{path}: not a readable zarr store ({type(exc).__name__}: "
                          f"{' '.join(str(exc).split())})") from exc
    if MARKER not in ds.attrs:
        raise ResultError(f"{path}: a zarr store, but not a bearstudy result (no '{MARKER}' attribute)")
    # every bearstudy store carries its manifest (written last): one without it is corrupt
    _check_manifest(path, ds.attrs.pop(MANIFEST, None), verify)
    try:
        order = ds.attrs.pop(ORDER, "").split()
        if order and set(order) == set(ds.data_vars):
            ds = ds[order]
        if load:
            ds = ds.load()
    except Exception as exc:
        raise ResultError(f"{path}: not a readable zarr store ({type(exc).__name__}: "
                          f"{' '.join(str(exc).split())})") from exc
    return ds

"""Zarr result stores: written atomically, opened with a clear error when broken or foreign.

Every store carries consolidated metadata, so that a plain ``xarray.open_zarr(path)`` opens it
without a warning and without listing the directory (Snakemake's ``.snakemake_timestamp``
marker inside a ``directory()`` output is then never looked at).  Zarr 3 writes the
consolidated members sorted by name, so plain ``open_zarr`` gives the variables in alphabetical
order; :func:`open_result` gives them in the order they were written (the ``ORDER`` attribute).

Safety (docs/reliability.md):

* a write never replaces what is not a bearstudy result (:func:`check_target`): a user's folder
  or file at the path is refused before anything runs, and nothing of it is touched;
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
from collections.abc import Iterator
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
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write a file to; it is moved into place only
    when the block finishes, so a reader never sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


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
        if os.path.lexists(path):
            if not is_result(path):  # appeared while this ran
                raise OutputError(f"{path}: exists and is not a bearstudy result: refusing to "
                                  "replace it (remove it or choose another output path)")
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
    return path


def _check_manifest(path: Path, manifest: dict, verify: bool) -> None:
    for rel, (size, crc) in manifest.items():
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
    manifest = ds.attrs.pop(MANIFEST, None)
    if isinstance(manifest, dict):  # stores written before the manifest have none
        _check_manifest(path, manifest, verify)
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

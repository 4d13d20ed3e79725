"""Zarr result stores: written atomically, opened with a clear error when broken or foreign.

Every store carries consolidated metadata, so that a plain ``xarray.open_zarr(path)`` opens it
without a warning and without listing the directory (Snakemake's ``.snakemake_timestamp``
marker inside a ``directory()`` output is then never looked at).  Zarr 3 writes the
consolidated members sorted by name, so plain ``open_zarr`` gives the variables in alphabetical
order; :func:`open_result` gives them in the order they were written (the ``ORDER`` attribute).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import uuid
import warnings
from collections.abc import Iterator
from pathlib import Path

import xarray as xr

MARKER = "bearstudy_version"  # attribute every complete bearstudy store carries
ORDER = "bearstudy_variables"  # the data variables in the order they were written


class ResultError(OSError):
    """A path does not hold a complete bearstudy result."""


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


def sweep_stale(path: Path) -> list[Path]:
    """Remove the temporaries that killed writers of ``path`` left behind (their process is gone)."""
    removed = []
    for tmp in path.parent.glob(f".{path.name}.tmp-*"):
        try:
            pid = int(tmp.name.rsplit(".tmp-", 1)[1].split("-")[0])
        except ValueError:
            continue
        if pid != os.getpid() and not _alive(pid):
            shutil.rmtree(tmp, ignore_errors=True)
            removed.append(tmp)
    return removed


def write_result(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to the zarr store ``path``: first under a temporary name beside it, then moved
    into place, so that an interrupted write never leaves a store that reads as complete.  The
    marker attribute that :func:`open_result` checks is written last, so even the temporary
    reads as incomplete until the data is all there."""
    import zarr

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sweep_stale(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        body = ds.copy(deep=False)
        marker = body.attrs.pop(MARKER, "unknown")
        body.attrs[ORDER] = " ".join(map(str, body.data_vars))
        with warnings.catch_warnings():  # "consolidated metadata is not part of the zarr 3 spec"
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            body.to_zarr(tmp, mode="w", consolidated=False)
            zarr.open_group(tmp, mode="r+").attrs[MARKER] = marker
            zarr.consolidate_metadata(tmp)  # last: the marker is in it
        if path.exists():
            old = path.with_name(f".{path.name}.old-{uuid.uuid4().hex[:8]}")
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return path


def open_result(path: str | os.PathLike, load: bool = True) -> xr.Dataset:
    """Open a bearstudy zarr store; a missing, truncated or foreign store raises ResultError."""
    path = Path(path)
    if not path.exists():
        raise ResultError(f"{path}: no such result store")
    try:
        try:
            ds = xr.open_zarr(path, consolidated=True)
        except Exception:  # a store from before stores were consolidated
            with warnings.catch_warnings():  # snakemake's timestamp file inside a directory() output
                warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
                ds = xr.open_zarr(path, consolidated=False)
        order = ds.attrs.pop(ORDER, "").split()
        if order and set(order) == set(ds.data_vars):
            ds = ds[order]
        if load:
            ds = ds.load()
    except Exception as exc:  # zarr/xarray raise many kinds here; the user needs one message
        raise ResultError(f"{path}: not a readable zarr store ({type(exc).__name__}: {exc})") from exc
    if MARKER not in ds.attrs:
        raise ResultError(f"{path}: a zarr store, but not a bearstudy result (no '{MARKER}' attribute)")
    return ds

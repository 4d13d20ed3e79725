"""Zarr result stores: written atomically, opened with a clear error when broken or foreign."""

from __future__ import annotations

import os
import shutil
import uuid
from pathlib import Path

import xarray as xr

MARKER = "bearstudy_version"  # attribute every complete bearstudy store carries


class ResultError(OSError):
    """A path does not hold a complete bearstudy result."""


def write_result(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to the zarr store ``path``: first under a temporary name beside it, then moved
    into place, so that an interrupted write never leaves a store that reads as complete."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{uuid.uuid4().hex[:8]}")
    try:
        ds.to_zarr(tmp, mode="w", consolidated=False)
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
        ds = xr.open_zarr(path, consolidated=False)
        if load:
            ds = ds.load()
    except Exception as exc:  # zarr/xarray raise many kinds here; the user needs one message
        raise ResultError(f"{path}: not a readable zarr store ({type(exc).__name__}: {exc})") from exc
    if MARKER not in ds.attrs:
        raise ResultError(f"{path}: a zarr store, but not a bearstudy result (no '{MARKER}' attribute)")
    return ds

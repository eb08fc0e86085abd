"""Writing and reading the averaged fields of a run directory (docs/RUN_DIRECTORY.md).

``fields.npz`` holds the time-averaged coarse-grained fields of :class:`yade_ext.ToroidalAverager`
(or of any host that produces the same dict); ``fields.vts`` the same fields as a VTK structured
grid for ParaView. Both files are written atomically: a temporary file in the same directory,
then :func:`os.replace`, so a run killed mid-write never leaves a truncated file.

Typical use, at every checkpoint and at the end of a run::

    from yade_ext.fields_io import write_run_fields
    write_run_fields(run_dir, averager)     # fields.npz + fields.vts
"""

import os
import tempfile

import numpy as np

#: File names inside a run directory.
FIELDS_NPZ = "fields.npz"
FIELDS_VTS = "fields.vts"


def _as_plain_arrays(fields):
    """Dict of NumPy arrays without object dtype (np.load(..., allow_pickle=False) can read it)."""
    out = {}
    for key, value in fields.items():
        arr = np.asarray(value)
        if arr.dtype == object:
            raise ValueError(
                f"fields[{key!r}] has dtype object; only numbers, bools and " f"strings can go into {FIELDS_NPZ}"
            )
        out[str(key)] = arr
    return out


def save_fields_npz(path, fields):
    """Write ``fields`` (dict of arrays and 0-d metadata) to ``path`` atomically.

    Args:
        path: target file (str or os.PathLike), normally ``RUN_DIR/fields.npz``; its directory
            must exist.
        fields: dict as returned by :meth:`yade_ext.ToroidalAverager.fields`.

    Returns:
        The path written (str).
    """
    path = os.fspath(path)
    arrays = _as_plain_arrays(fields)
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def load_fields_npz(path):
    """Read ``fields.npz`` into a dict of arrays (0-d arrays for the metadata)."""
    with np.load(os.fspath(path), allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def write_run_fields(run_dir, source, vts=True):
    """Write ``fields.npz`` (and ``fields.vts`` when ``vts``) into ``run_dir``, atomically.

    Args:
        run_dir: the run directory (must exist).
        source: a :class:`yade_ext.ToroidalAverager` or a fields dict.
        vts: also write the VTK structured grid.

    Returns:
        dict with the paths written: ``{"npz": ..., "vts": ...}``.
    """
    from . import _yade_ext  # the compiled module (fields.vts is written by the VTK C++ library)

    run_dir = os.fspath(run_dir)
    fields = source.fields() if hasattr(source, "fields") else dict(source)
    out = {"npz": save_fields_npz(os.path.join(run_dir, FIELDS_NPZ), fields)}
    if vts:
        vts_path = os.path.join(run_dir, FIELDS_VTS)
        _yade_ext.write_fields_vts(vts_path, fields)
        out["vts"] = vts_path
    return out

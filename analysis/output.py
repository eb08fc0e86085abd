"""Writing results: JSON-safe values and all-or-nothing file writes."""

import json
import math
import os
import tempfile

import numpy as np


def jsonable(obj):
    """Convert ``obj`` to JSON-safe Python: numpy scalars/arrays to Python, NaN and
    +-inf to None (JSON has neither; the summary says why where it matters)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, np.str_):
        return str(obj)
    return obj


def dumps_json(obj):
    """JSON text of :func:`jsonable` (obj), sorted keys kept in insertion order."""
    return json.dumps(jsonable(obj), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_files(out_dir, files):
    """Write ``files`` (name -> bytes or str) into ``out_dir`` all or nothing.

    Every file is first written to a temporary file in ``out_dir``; only when all of them
    are complete are they moved into place with os.replace (atomic per file), so a failure
    leaves no partial output. ``out_dir`` is created if needed.
    """
    os.makedirs(out_dir, exist_ok=True)
    temps = []
    try:
        for name, data in files.items():
            if isinstance(data, str):
                data = data.encode("utf-8")
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=out_dir)
            temps.append((tmp, os.path.join(out_dir, name)))
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
    except BaseException:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise
    for tmp, final in temps:
        os.replace(tmp, final)
    return [final for _, final in temps]

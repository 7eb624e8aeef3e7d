"""What every FMU builder shares: the build record inside the archive, and writing the
archive atomically."""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
import zipfile
from pathlib import Path

#: The build record every FMU built here carries: component, FMI version, source hash.
BUILD_RECORD = "resources/ves_build.json"


def built_hash(path: Path) -> str | None:
    """Source hash recorded in a built FMU, or None if it has none or is unreadable."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read(BUILD_RECORD))["source_hash"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


@contextlib.contextmanager
def atomic_archive(path: Path, record: dict):
    """A ``ZipFile`` to fill, written to a private temporary name and renamed onto
    ``path`` only when complete: concurrent builds never see a half-written FMU. The
    build ``record`` is added as :data:`BUILD_RECORD`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".fmu.partial", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
            yield z
            z.writestr(BUILD_RECORD, json.dumps(record, indent=2))
        tmp.chmod(0o644)
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()

"""Writing MATLAB 5 files column by column, compressed, in bounded memory.

``scipy.io.savemat`` builds every variable in memory, and compresses each as one buffer,
so a long run's results (an hour at 100 Hz of 60 variables is 170 MB) would need several
times their size. This writer streams each variable from the recorded rows (a memory map
for long runs) through ``zlib`` into the file, a block of rows at a time: the elements are
MATLAB's own (level 5 MAT-file format: ``miCOMPRESSED`` wrapping ``miMATRIX`` of class
double, or a struct of double fields), so MATLAB, Octave and ``scipy.io.loadmat`` read
them. Small variables (the cell array of names) still go through scipy.
"""
from __future__ import annotations

import ctypes
import mmap
import struct
import zlib
from io import BytesIO

import numpy as np

_MI_INT8, _MI_INT32, _MI_UINT32, _MI_DOUBLE, _MI_MATRIX, _MI_COMPRESSED = 1, 5, 6, 9, 14, 15
_MX_STRUCT, _MX_DOUBLE = 2, 6
#: Field names are padded to this length (MATLAB's limit is 63 characters).
FIELD_NAME_LENGTH = 64
#: Bytes of rows read at a time. This bounds what one block holds: the pages of a memory-
#: mapped spool resident until they are given back (4 MiB; 65 536 rows of 61 columns, the
#: former block, were 32 MB) and the converted part of a column (1/61 of that). Larger
#: blocks are no faster: each pass over a column touches every page of the rows anyway.
BLOCK_BYTES = 4 << 20


def _tag(mdtype: int, nbytes: int) -> bytes:
    return struct.pack("<ii", mdtype, nbytes)


def _padded(data: bytes) -> bytes:
    return data + b"\0" * (-len(data) % 8)


def _element(mdtype: int, data: bytes) -> bytes:
    return _tag(mdtype, len(data)) + _padded(data)


def _matrix_header(cls: int, dims: tuple[int, int], name: str) -> bytes:
    """Array flags, dimensions and name: the start of a miMATRIX's content."""
    return (_element(_MI_UINT32, struct.pack("<II", cls, 0)) + _element(_MI_INT32, struct.pack("<ii", *dims))
            + _element(_MI_INT8, name.encode("ascii")))


def _double_matrix_size(name: str, rows: int, cols: int) -> int:
    return len(_matrix_header(_MX_DOUBLE, (rows, cols), name)) + 8 + 8 * rows * cols


class _Compressed:
    """One ``miCOMPRESSED`` element: its byte count is patched once the stream is done."""

    def __init__(self, f):
        self.f = f
        self.start = f.tell()
        f.write(_tag(_MI_COMPRESSED, 0))
        self.z = zlib.compressobj()
        self.n = 0

    def write(self, data) -> None:
        """``data``: bytes or a contiguous buffer (a numpy block)."""
        out = self.z.compress(data)
        self.f.write(out)
        self.n += len(out)

    def close(self) -> None:
        out = self.z.flush()
        self.f.write(out)
        self.n += len(out)
        end = self.f.tell()
        self.f.seek(self.start + 4)
        self.f.write(struct.pack("<i", self.n))
        self.f.seek(end)


def release_pages(data: np.ndarray, r0: int, r1: int) -> None:
    """Give back the pages of rows r0..r1 of a memory-mapped ``data`` (they are clean and
    on disk): a column-major pass over a row-major file touches every page, and the
    resident pages would otherwise add up to the whole file."""
    mm = getattr(data, "_mmap", None)
    if mm is None or not hasattr(mm, "madvise"):
        return
    page = mmap.PAGESIZE
    start = (int(data.offset) + r0 * data.strides[0]) // page * page
    end = int(data.offset) + r1 * data.strides[0]
    if end > start:
        mm.madvise(mmap.MADV_DONTNEED, start, end - start)


def _malloc_trim():
    try:
        return ctypes.CDLL(None).malloc_trim     # glibc
    except (OSError, AttributeError, TypeError):
        return None


_MALLOC_TRIM = _malloc_trim()


def release_heap() -> None:
    """Give the free memory of the C heap back to the system (glibc's ``malloc_trim``; a
    no-op elsewhere). glibc returns a large block when it is freed only while the block is
    above its mmap threshold, which rises with every such free; below it, freed memory
    stays in the heap, counted in the resident set, until it is reused or trimmed."""
    if _MALLOC_TRIM is not None:
        _MALLOC_TRIM(0)


def _blocks(data: np.ndarray):
    """(r0, r1) row ranges of about :data:`BLOCK_BYTES` of ``data`` each."""
    rows = data.shape[0]
    step = max(1, BLOCK_BYTES // max(8, abs(data.strides[0])))
    for r0 in range(0, rows, step):
        yield r0, min(rows, r0 + step)


def _write_columns(sink, data: np.ndarray, columns) -> None:
    """The double data of ``data[:, columns]`` in MATLAB's column-major order, by blocks."""
    buf = np.empty(next(_blocks(data), (0, 0))[1], dtype="<f8")
    for j in columns:
        for r0, r1 in _blocks(data):
            part = buf[:r1 - r0]
            part[...] = data[r0:r1, j]
            sink(part)          # zlib reads the buffer as it is: no bytes copy
            release_pages(data, r0, r1)


def column(data: np.ndarray, j: int) -> np.ndarray:
    """Column ``j`` of the rows as a contiguous array, read by blocks; the pages of a
    memory-mapped spool are given back as they are read (plots, summaries)."""
    out = np.empty(data.shape[0])
    for r0, r1 in _blocks(data):
        out[r0:r1] = data[r0:r1, j]
        release_pages(data, r0, r1)
    return out


def write_double(f, name: str, data: np.ndarray, columns) -> None:
    """Variable ``name``: the matrix ``data[:, columns]`` (rows x len(columns))."""
    rows, cols = data.shape[0], len(columns)
    z = _Compressed(f)
    z.write(_tag(_MI_MATRIX, _double_matrix_size(name, rows, cols)))
    z.write(_matrix_header(_MX_DOUBLE, (rows, cols), name))
    z.write(_tag(_MI_DOUBLE, 8 * rows * cols))
    _write_columns(z.write, data, columns)
    z.close()


def write_struct(f, name: str, fields: dict[str, int], data: np.ndarray) -> None:
    """Variable ``name``: a 1 x 1 struct whose field ``k`` is the column ``data[:, fields[k]]``."""
    rows = data.shape[0]
    names = b"".join(k.encode("ascii")[:FIELD_NAME_LENGTH - 1].ljust(FIELD_NAME_LENGTH, b"\0") for k in fields)
    head = (_matrix_header(_MX_STRUCT, (1, 1), name)
            + struct.pack("<HHi", _MI_INT32, 4, FIELD_NAME_LENGTH)      # small data element
            + _element(_MI_INT8, names))
    field_size = _double_matrix_size("", rows, 1)
    z = _Compressed(f)
    z.write(_tag(_MI_MATRIX, len(head) + len(fields) * (8 + field_size)))
    z.write(head)
    for j in fields.values():
        z.write(_tag(_MI_MATRIX, field_size))
        z.write(_matrix_header(_MX_DOUBLE, (rows, 1), ""))
        z.write(_tag(_MI_DOUBLE, 8 * rows))
        _write_columns(z.write, data, [j])
    z.close()


def write_header(f, small: dict) -> None:
    """The file header and the small variables ``small`` (written by scipy)."""
    from scipy.io.matlab import savemat
    buf = BytesIO()
    savemat(buf, small, do_compression=True, long_field_names=True)
    f.write(buf.getvalue())

"""the HDF5 superblock's file-consistency flags: read them, and clear them as `h5clear -s` does.

HDF5 (superblock versions 2 and 3, what libver "latest" writes) sets these flags when it opens
a file for writing and clears them when it closes it. A writer that dies leaves them set, and
then HDF5 refuses to open the file for writing, and (unless the writer was in SWMR mode) for
reading too, although its content is whole. Version 2/3 layout (HDF5 file format
specification, "Superblock"): the signature, at byte 0 or at 512, 1024, 2048, ... after a user
block; version (1 byte), size of offsets O and of lengths (1 byte each), the flags (1 byte);
four addresses of O bytes each; a Jenkins lookup3 checksum of all the bytes before it.
"""

import os

SIGNATURE = b"\x89HDF\r\n\x1a\n"
WRITE_ACCESS, SWMR_WRITE = 0x01, 0x04   # the flag bits HDF5 sets while a file is open
_FLAGS = 11                             # offset of the flags byte in the superblock
_M = 0xFFFFFFFF


def _rot(x, k):
    return ((x << k) | (x >> (32 - k))) & _M


def lookup3(data, initval=0):
    """Bob Jenkins' lookup3 hash of bytes, little-endian word order (hashlittle): HDF5's
    metadata checksum (H5_checksum_metadata)."""
    n = len(data)
    a = b = c = (0xDEADBEEF + n + initval) & _M

    def word(i):
        return int.from_bytes(data[i:i + 4], "little")

    i = 0
    while n - i > 12:
        a, b, c = (a + word(i)) & _M, (b + word(i + 4)) & _M, (c + word(i + 8)) & _M
        # mix: reversible, so no information in (a, b, c) is lost between blocks
        a = ((a - c) & _M) ^ _rot(c, 4)
        c = (c + b) & _M
        b = ((b - a) & _M) ^ _rot(a, 6)
        a = (a + c) & _M
        c = ((c - b) & _M) ^ _rot(b, 8)
        b = (b + a) & _M
        a = ((a - c) & _M) ^ _rot(c, 16)
        c = (c + b) & _M
        b = ((b - a) & _M) ^ _rot(a, 19)
        a = (a + c) & _M
        c = ((c - b) & _M) ^ _rot(b, 4)
        b = (b + a) & _M
        i += 12
    if i == n:   # only an empty key ends here: every other one has a last block of 1..12
        return c
    last = data[i:] + bytes(12 - (n - i))   # the missing bytes of the last block add nothing
    a = (a + int.from_bytes(last[0:4], "little")) & _M
    b = (b + int.from_bytes(last[4:8], "little")) & _M
    c = (c + int.from_bytes(last[8:12], "little")) & _M
    # final: every input bit affects every bit of c
    c = ((c ^ b) - _rot(b, 14)) & _M
    a = ((a ^ c) - _rot(c, 11)) & _M
    b = ((b ^ a) - _rot(a, 25)) & _M
    c = ((c ^ b) - _rot(b, 16)) & _M
    a = ((a ^ c) - _rot(c, 4)) & _M
    b = ((b ^ a) - _rot(a, 14)) & _M
    c = ((c ^ b) - _rot(b, 24)) & _M
    return c


def _locate(fh):
    """(offset, bytes) of a version 2/3 superblock in an open binary file, or None."""
    size = os.fstat(fh.fileno()).st_size
    at = 0
    while at + 12 <= size:
        fh.seek(at)
        head = fh.read(12)
        if head[:8] == SIGNATURE:
            if head[8] not in (2, 3) or head[9] not in (2, 4, 8):
                return None    # versions 0 and 1 keep no flags that block opening
            fh.seek(at)
            block = fh.read(12 + 4 * head[9] + 4)
            return (at, block) if len(block) == 12 + 4 * head[9] + 4 else None
        at = 512 if at == 0 else 2 * at
    return None


def _checksum_ok(block):
    return lookup3(block[:-4]) == int.from_bytes(block[-4:], "little")


def flags(path):
    """The superblock's consistency flags (0 when the file was closed properly), or None when
    path has no version 2/3 superblock with a valid checksum."""
    with open(path, "rb") as fh:
        found = _locate(fh)
    if found is None or not _checksum_ok(found[1]):
        return None
    return found[1][_FLAGS]


def clear(path):
    """Zero the consistency flags of path's superblock in place (its checksum recomputed and the
    file fsynced); returns the flags it had. Only for a file that no program has open."""
    with open(path, "r+b") as fh:
        found = _locate(fh)
        if found is None or not _checksum_ok(found[1]):
            raise ValueError(f"{path}: no HDF5 superblock of version 2 or 3 to clear")
        at, block = found
        if block[_FLAGS] == 0:
            return 0
        new = bytearray(block)
        new[_FLAGS] = 0
        new[-4:] = lookup3(bytes(new[:-4])).to_bytes(4, "little")
        fh.seek(at)
        fh.write(bytes(new))   # one small write inside the first block of the file
        fh.flush()
        os.fsync(fh.fileno())
    return block[_FLAGS]


def cleared_view(path):
    """A read-only binary file object of path in which the superblock's flags read as 0 (and
    its checksum matches): HDF5 opens a file left flagged through it without changing it."""
    return _ClearedView(path)


class _ClearedView:
    """File-like object for h5py.File(obj, "r"): reads path, the superblock patched."""

    def __init__(self, path):
        self._fh = open(path, "rb")  # noqa: SIM115 - open while h5py reads through it
        found = _locate(self._fh)
        if found is None or not _checksum_ok(found[1]):
            self._fh.close()
            raise ValueError(f"{path}: no HDF5 superblock of version 2 or 3")
        at, block = found
        new = bytearray(block)
        new[_FLAGS] = 0
        new[-4:] = lookup3(bytes(new[:-4])).to_bytes(4, "little")
        self._at, self._patch = at, bytes(new)
        self._fh.seek(0)

    def read(self, n=-1):
        start = self._fh.tell()
        data = self._fh.read(n)
        lo, hi = max(start, self._at), min(start + len(data), self._at + len(self._patch))
        if lo < hi:
            data = bytearray(data)
            data[lo - start:hi - start] = self._patch[lo - self._at:hi - self._at]
            data = bytes(data)
        return data

    def readinto(self, buf):
        data = self.read(len(buf))
        buf[:len(data)] = data
        return len(data)

    def seek(self, pos, whence=0):
        return self._fh.seek(pos, whence)

    def tell(self):
        return self._fh.tell()

    def close(self):
        self._fh.close()

    def __del__(self):
        try:
            self._fh.close()
        except (AttributeError, OSError):
            pass

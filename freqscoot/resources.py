"""What the machine has to give a large job: available memory and free disk space [bytes].

A job that would not fit (a sweep of 10^10 configurations) is refused up front against these,
with its own measured cost per item, instead of starting and then swapping, filling the disk
or ending in ``MemoryError`` hours later.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

__all__ = ["available_memory", "free_disk", "format_bytes"]


def available_memory() -> tuple[int, str] | None:
    """Memory a new allocation can take without swapping [bytes], and where the figure comes from.

    * Linux: ``MemAvailable`` of ``/proc/meminfo`` (the kernel's estimate, free memory plus the page
      cache it can reclaim); if that cannot be read, ``os.sysconf("SC_AVPHYS_PAGES")`` pages (free
      memory only: lower, so never more permissive).
    * Windows: ``ullAvailPhys`` of ``GlobalMemoryStatusEx``.
    * Other systems with ``os.sysconf``: ``SC_AVPHYS_PAGES`` if they have it, else the total physical
      memory ``SC_PHYS_PAGES`` (macOS: an upper bound, so a job larger than the machine is still refused).
    * None where none of these answers; callers then make no memory check.
    """
    if sys.platform.startswith("linux"):
        try:
            with open("/proc/meminfo", encoding="ascii") as fh:
                for line in fh:
                    if line.startswith("MemAvailable:"):
                        return int(line.split()[1]) * 1024, "MemAvailable"
        except (OSError, ValueError, IndexError):
            pass
    if sys.platform == "win32":
        return _windows_available()
    for name, what in (("SC_AVPHYS_PAGES", "free physical memory"), ("SC_PHYS_PAGES", "physical memory")):
        try:
            pages, size = os.sysconf(name), os.sysconf("SC_PAGE_SIZE")
        except (AttributeError, ValueError, OSError):
            continue
        if pages > 0 and size > 0:
            return int(pages) * int(size), what
    return None


def _windows_available() -> tuple[int, str] | None:  # pragma: no cover (not run on the Linux CI)
    import ctypes

    class MemoryStatusEx(ctypes.Structure):
        _fields_ = [("dwLength", ctypes.c_ulong), ("dwMemoryLoad", ctypes.c_ulong),
                    ("ullTotalPhys", ctypes.c_ulonglong), ("ullAvailPhys", ctypes.c_ulonglong),
                    ("ullTotalPageFile", ctypes.c_ulonglong), ("ullAvailPageFile", ctypes.c_ulonglong),
                    ("ullTotalVirtual", ctypes.c_ulonglong), ("ullAvailVirtual", ctypes.c_ulonglong),
                    ("ullAvailExtendedVirtual", ctypes.c_ulonglong)]

    status = MemoryStatusEx()
    status.dwLength = ctypes.sizeof(MemoryStatusEx)
    if not ctypes.windll.kernel32.GlobalMemoryStatusEx(ctypes.byref(status)):
        return None
    return int(status.ullAvailPhys), "available physical memory"


def free_disk(path: "str | Path") -> int | None:
    """Free space [bytes] of the file system ``path`` would be written to (its nearest existing
    folder), or None if that cannot be told."""
    p = Path(os.path.realpath(path))
    for folder in (p.parent, *p.parent.parents):
        if folder.is_dir():
            try:
                return int(shutil.disk_usage(folder).free)
            except OSError:
                return None
    return None


def format_bytes(n: float) -> str:
    """``n`` bytes in decimal units, three significant digits: ``'4.93 TB'``, ``'570 B'``."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 999.5 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    raise AssertionError("unreachable")

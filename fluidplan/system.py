"""What the machine can give a job (standard library only): the io readers and the CLI's
guards both ask here.

Memory is bounded by whichever of these is smallest:

* ``MemAvailable`` in ``/proc/meminfo``: what the kernel says a new allocation
  can get without swapping (a *soft* limit: swap may give more);
* the address-space limit ``RLIMIT_AS`` (``ulimit -v``) less the address
  space this process already maps, and the data limit ``RLIMIT_DATA``
  (``ulimit -d``) less its data segment: *hard*, an allocation past them fails
  (and a C library may crash rather than report it);
* the memory limit of every cgroup this process is in, v2 (``memory.max``
  less ``memory.current``) or v1 (``memory.limit_in_bytes`` less
  ``memory.usage_in_bytes``), up to the root: *hard*, past it the kernel's
  OOM killer ends the process.  Reclaimable page cache (``inactive_file``)
  does not count as used.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

__all__ = ["available_memory", "memory_limit_source", "memory_limits", "hard_memory_limit",
           "address_space_limit", "MemoryLimit"]

#: Where the kernel's views are read (tests point these at fakes).
PROC_SELF = Path("/proc/self")
MEMINFO = Path("/proc/meminfo")
CGROUP_ROOT = Path("/sys/fs/cgroup")
#: A cgroup or rlimit at or above this many bytes means "no limit".
UNLIMITED = 1 << 60


@dataclass(frozen=True)
class MemoryLimit:
    """Bytes a new allocation may still get under one limit, and what sets that limit."""

    bytes: int
    source: str
    hard: bool
    #: "available", "address-space", "data" or "cgroup"
    kind: str = "available"


def _read(path: Path) -> str | None:
    try:
        with open(path, encoding="ascii", errors="replace") as fh:
            return fh.read(1 << 16)
    except (OSError, ValueError):
        return None


def _int(text: str | None) -> int | None:
    if text is None:
        return None
    text = text.strip()
    return int(text) if text.isascii() and text.isdigit() else None


def _status_kib(key: str) -> int | None:
    """A ``kB`` field of ``/proc/self/status`` (``VmSize``, ``VmData``), in bytes."""
    text = _read(PROC_SELF / "status") or ""
    for line in text.splitlines():
        if line.startswith(key + ":"):
            parts = line.split()
            return int(parts[1]) * 1024 if len(parts) > 1 and parts[1].isdigit() else None
    return None


def _meminfo() -> MemoryLimit | None:
    text = _read(MEMINFO)
    for line in (text or "").splitlines():
        if line.startswith("MemAvailable:"):
            parts = line.split()
            if len(parts) > 1 and parts[1].isdigit():
                return MemoryLimit(int(parts[1]) * 1024, "available memory (MemAvailable)",
                                   False)
    try:
        return MemoryLimit(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"),
                           "available memory", False)
    except (ValueError, OSError, AttributeError):
        return None


def _rlimits() -> list[MemoryLimit]:
    try:
        import resource
    except ImportError:          # not on this platform
        return []
    out = []
    for name, used_key, what, kind in (
            ("RLIMIT_AS", "VmSize", "address-space limit (ulimit -v)", "address-space"),
            ("RLIMIT_DATA", "VmData", "data-segment limit (ulimit -d)", "data")):
        which = getattr(resource, name, None)
        if which is None:
            continue
        try:
            soft, _ = resource.getrlimit(which)
        except (OSError, ValueError):
            continue
        if soft == resource.RLIM_INFINITY or soft < 0 or soft >= UNLIMITED:
            continue
        used = _status_kib(used_key) or 0
        out.append(MemoryLimit(max(soft - used, 0), f"{what}: {soft / 2**30:.3g} GiB, "
                               f"{used / 2**30:.3g} GiB in use", True, kind))
    return out


def _cgroup_dirs() -> list[tuple[Path, int]]:
    """The cgroup folders of this process, innermost first, with their version (1 or 2)."""
    text = _read(PROC_SELF / "cgroup") or ""
    out: list[tuple[Path, int]] = []
    for line in text.splitlines():
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, rel = parts
        rel = rel.strip().lstrip("/")
        if controllers == "":           # v2; on a hybrid host it is mounted at unified/
            unified = CGROUP_ROOT / "unified"
            base, version = (unified if unified.is_dir() else CGROUP_ROOT), 2
        elif "memory" in controllers.split(","):
            base, version = CGROUP_ROOT / "memory", 1
        else:
            continue
        d = base / rel if rel else base
        while True:                     # the cgroup and each of its ancestors
            out.append((d, version))
            if d == base or base not in d.parents:
                break
            d = d.parent
    if not out:                         # no /proc: the root of either hierarchy
        out = [(CGROUP_ROOT, 2), (CGROUP_ROOT / "memory", 1)]
    return list(dict.fromkeys(out))


def _inactive_file(d: Path) -> int:
    for line in (_read(d / "memory.stat") or "").splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] in ("inactive_file", "total_inactive_file"):
            return int(parts[1]) if parts[1].isdigit() else 0
    return 0


def _cgroups() -> list[MemoryLimit]:
    out = []
    for d, version in _cgroup_dirs():
        if version == 2:
            limit, used = _int(_read(d / "memory.max")), _int(_read(d / "memory.current"))
            name = "memory.max"
        else:
            limit = _int(_read(d / "memory.limit_in_bytes"))
            used = _int(_read(d / "memory.usage_in_bytes"))
            name = "memory.limit_in_bytes"
        if limit is None or limit >= UNLIMITED:
            continue
        in_use = max((used or 0) - _inactive_file(d), 0)
        out.append(MemoryLimit(max(limit - in_use, 0), f"cgroup limit ({d / name}: "
                               f"{limit / 2**30:.3g} GiB, {in_use / 2**30:.3g} GiB in use)",
                               True, "cgroup"))
    return out


def address_space_limit() -> int | None:
    """The soft ``RLIMIT_AS`` in bytes (``ulimit -v``), or ``None`` when unlimited."""
    try:
        import resource
    except ImportError:
        return None
    try:
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (OSError, ValueError, AttributeError):
        return None
    if soft == resource.RLIM_INFINITY or soft < 0 or soft >= UNLIMITED:
        return None
    return int(soft)


def memory_limits() -> list[MemoryLimit]:
    """Every limit on new allocations this process is under, smallest first."""
    found = [m for m in [_meminfo(), *_rlimits(), *_cgroups()] if m is not None]
    return sorted(found, key=lambda m: m.bytes)


def available_memory() -> int | None:
    """Bytes a new allocation can get: the smallest of :func:`memory_limits`, if any."""
    limits = memory_limits()
    return limits[0].bytes if limits else None


def hard_memory_limit() -> MemoryLimit | None:
    """The smallest limit that fails an allocation past it (rlimits, cgroups), if any."""
    return next((m for m in memory_limits() if m.hard), None)


def memory_limit_source() -> str:
    """What sets :func:`available_memory`, in words."""
    limits = memory_limits()
    return limits[0].source if limits else "unknown"


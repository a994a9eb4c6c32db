"""fluidplan.system: the memory a job may use, from every limit the process is under."""

from __future__ import annotations

from pathlib import Path

import pytest

import fluidplan.system as system

GiB = 2**30


@pytest.fixture()
def fake(tmp_path, monkeypatch):
    """A fake /proc/self, /proc/meminfo and /sys/fs/cgroup, and no rlimit."""
    proc, cg = tmp_path / "proc", tmp_path / "cgroup"
    proc.mkdir()
    cg.mkdir()
    (tmp_path / "meminfo").write_text(f"MemTotal: 1 kB\nMemAvailable: {16 * GiB // 1024} kB\n")
    (proc / "status").write_text(f"VmSize:\t{GiB // 1024} kB\nVmData:\t{GiB // 2048} kB\n")
    (proc / "cgroup").write_text("0::/\n")
    monkeypatch.setattr(system, "PROC_SELF", proc)
    monkeypatch.setattr(system, "MEMINFO", tmp_path / "meminfo")
    monkeypatch.setattr(system, "CGROUP_ROOT", cg)
    import resource

    limits = {}
    monkeypatch.setattr(resource, "getrlimit",
                        lambda which: limits.get(which, (resource.RLIM_INFINITY,) * 2))
    return proc, cg, limits


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_without_limits_it_is_memavailable(fake):
    assert system.available_memory() == 16 * GiB
    assert system.memory_limit_source() == "available memory (MemAvailable)"
    assert system.hard_memory_limit() is None


def test_the_address_space_limit_less_what_is_mapped(fake):
    import resource

    _, _, limits = fake
    limits[resource.RLIMIT_AS] = (8 * GiB, resource.RLIM_INFINITY)
    assert system.available_memory() == 7 * GiB                   # 8 GiB less VmSize 1 GiB
    assert system.memory_limit_source().startswith("address-space limit (ulimit -v): 8 GiB")
    assert system.hard_memory_limit().kind == "address-space"
    assert system.address_space_limit() == 8 * GiB
    limits[resource.RLIMIT_DATA] = (2 * GiB, 2 * GiB)
    assert system.available_memory() == int(1.5 * GiB)             # 2 GiB less VmData
    assert system.memory_limit_source().startswith("data-segment limit (ulimit -d)")


def test_cgroup_v2_limits_of_the_group_and_its_ancestors(fake):
    proc, cg, _ = fake
    (proc / "cgroup").write_text("0::/user.slice/job\n")
    _write(cg / "user.slice" / "job" / "memory.max", "max\n")
    _write(cg / "user.slice" / "job" / "memory.current", "0\n")
    _write(cg / "user.slice" / "memory.max", f"{4 * GiB}\n")
    _write(cg / "user.slice" / "memory.current", f"{GiB}\n")
    _write(cg / "user.slice" / "memory.stat", f"anon 1\ninactive_file {GiB // 2}\n")
    # 4 GiB less 1 GiB in use, of which 0.5 GiB is reclaimable page cache
    assert system.available_memory() == int(3.5 * GiB)
    assert "user.slice/memory.max" in system.memory_limit_source()
    assert system.hard_memory_limit().kind == "cgroup"


def test_cgroup_v1_memory_controller(fake):
    proc, cg, _ = fake
    (proc / "cgroup").write_text("4:memory:/docker/abc\n1:cpu:/docker/abc\n")
    _write(cg / "memory" / "docker" / "abc" / "memory.limit_in_bytes", f"{2 * GiB}\n")
    _write(cg / "memory" / "docker" / "abc" / "memory.usage_in_bytes", f"{GiB // 4}\n")
    _write(cg / "memory" / "memory.limit_in_bytes", "9223372036854771712\n")   # unlimited
    assert system.available_memory() == int(1.75 * GiB)
    assert "memory.limit_in_bytes" in system.memory_limit_source()


def test_a_cgroup_path_absent_from_this_view_and_garbage_are_ignored(fake):
    proc, cg, _ = fake
    (proc / "cgroup").write_text("4:memory:/not/here\n0::/gone\nnonsense\n")
    _write(cg / "memory.max", "lots\n")
    assert system.available_memory() == 16 * GiB


def test_the_guard_takes_the_smallest_and_never_more_than_a_hard_one(fake):
    import resource

    from fluidplan.cli.resources import memory_limit

    _, _, limits = fake
    assert memory_limit(None) == (16 * GiB, "available memory (MemAvailable)")
    assert memory_limit(32 * GiB) == (32 * GiB, "--max-memory")       # swap: the user knows
    limits[resource.RLIMIT_AS] = (3 * GiB, resource.RLIM_INFINITY)
    got, src = memory_limit(32 * GiB)
    assert got == 2 * GiB and src.startswith("address-space limit")     # but not past ulimit
    assert memory_limit(GiB) == (GiB, "--max-memory")

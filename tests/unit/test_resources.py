"""The memory a run may use (relsph.resources): RELSPH_MEMORY_LIMIT sizes and the limit of the
process's control group (a container's, a batch job's), read from a fake cgroup tree."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from relsph import resources
from relsph.config import ConfigError


@pytest.mark.parametrize("text, size", [
    ("100000", 1e5), ("64e9", 64e9), ("8G", 8e9), ("8GB", 8e9), ("8 GB", 8e9), ("512k", 512e3),
    ("512Mi", 512 * 2.0**20), ("1.5GiB", 1.5 * 2.0**30), ("2Ti", 2.0 * 2.0**40), (" 3M ", 3e6),
])  # fmt: skip
def test_memory_sizes(text: str, size: float) -> None:
    assert resources.parse_memory_size(text) == pytest.approx(size, rel=1e-15)


@pytest.mark.parametrize("text", ["abc", "1 MBB", "8g", "-5", "0", "0G", "G", "8 Gb", "1e", ""])
def test_malformed_memory_sizes(text: str) -> None:
    with pytest.raises(ValueError):
        resources.parse_memory_size(text)


def test_malformed_limit_is_a_config_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RELSPH_MEMORY_LIMIT", "8 gigs")
    with pytest.raises(ConfigError) as err:
        resources.available_memory()
    assert str(err.value) == ("relsph: config: RELSPH_MEMORY_LIMIT: '8 gigs' is not a memory size "
                              "(bytes, or a number with k, M, G, T, Ki, Mi, Gi or Ti)")
    monkeypatch.setenv("RELSPH_MEMORY_LIMIT", "2Gi")
    assert resources.available_memory() == 2.0**31


def fake_cgroup(tmp_path: Path, proc: str, files: dict[str, str]) -> tuple[Path, Path]:
    (tmp_path / "proc").write_text(proc, encoding="utf-8")
    root = tmp_path / "cgroup"
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text, encoding="utf-8")
    return tmp_path / "proc", root


def test_cgroup_v2_limit(tmp_path: Path) -> None:
    proc, root = fake_cgroup(tmp_path, "0::/slurm/job_7\n", {
        "slurm/job_7/memory.max": "4294967296\n", "slurm/job_7/memory.current": "1073741824\n",
        "memory.max": "max\n",  # the mount's own root: not this process's group
    })  # fmt: skip
    assert resources.cgroup_memory_left(proc, root) == 3 * 2.0**30


def test_cgroup_v2_container_root_and_no_limit(tmp_path: Path) -> None:
    # inside a container the group path of /proc/self/cgroup is not under the mount: its root is the group
    proc, root = fake_cgroup(tmp_path, "0::/docker/abc\n", {"memory.max": "2000000000\n", "memory.current": "500000000\n"})
    assert resources.cgroup_memory_left(proc, root) == 1.5e9
    (tmp_path / "b").mkdir()
    proc, root = fake_cgroup(tmp_path / "b", "0::/\n", {"memory.max": "max\n"})
    assert resources.cgroup_memory_left(proc, root) is None


def test_cgroup_v1_limit_and_unlimited(tmp_path: Path) -> None:
    proc_text = "5:cpu,cpuacct:/\n4:memory:/job/12\n0::/\n"
    proc, root = fake_cgroup(tmp_path, proc_text, {
        "memory/job/12/memory.limit_in_bytes": "1000000000\n", "memory/job/12/memory.usage_in_bytes": "1200000000\n",
    })  # fmt: skip
    assert resources.cgroup_memory_left(proc, root) == 0.0  # over its limit: nothing left
    (root / "memory/job/12/memory.limit_in_bytes").write_text("9223372036854771712\n", encoding="utf-8")
    assert resources.cgroup_memory_left(proc, root) is None  # v1's "no limit"
    assert resources.cgroup_memory_left(tmp_path / "missing", root) is None


def test_available_memory_is_at_most_the_machines(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("RELSPH_MEMORY_LIMIT", raising=False)
    monkeypatch.setattr(resources, "cgroup_memory_left", lambda: 1.25e9)
    have = resources.available_memory()
    assert have is not None and have <= 1.25e9
    monkeypatch.setattr(resources, "cgroup_memory_left", lambda: None)
    machine = resources.available_memory()
    assert machine is not None and math.isfinite(machine) and machine > 0

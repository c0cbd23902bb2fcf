"""Every C++ file includes the standard headers of what it uses, itself or through one of the
project's headers, never through another standard header: which standard header includes which
changes between compilers and their versions (GCC 13 dropped several transitive includes, and
libc++ differs again), so a file that builds here only by such luck fails on another machine."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional

ROOT = Path(__file__).resolve().parents[2]
CPP = ROOT / "cpp"
SEARCH = (CPP / "include", CPP / "src", CPP / "bindings")

#: standard names and the headers that declare them (any one of them will do)
DECLARED_IN: dict[str, tuple[str, ...]] = {
    r"\bstd::u?int(8|16|32|64)_t\b": ("cstdint",),
    r"\bstd::(size_t|ptrdiff_t)\b": ("cstddef", "cstdint", "cstdlib", "cstring", "cstdio"),
    r"\bstd::(runtime_error|invalid_argument|out_of_range|logic_error|domain_error|range_error|overflow_error)\b": ("stdexcept",),
    r"\bstd::numeric_limits\b": ("limits",),
    r"\bstd::(sort|min|max|clamp|fill|copy|max_element|min_element|lower_bound|upper_bound|stable_sort|find|find_if|any_of|all_of|none_of|count_if|nth_element|reverse|unique|transform|for_each|fill_n|copy_n|minmax|remove_if)\b": ("algorithm",),
    r"\bstd::(accumulate|iota|inner_product|partial_sum|exclusive_scan|inclusive_scan)\b": ("numeric",),
    r"\bstd::(sqrt|exp|log|pow|fabs|isfinite|isnan|hypot|cosh|sinh|tanh|atanh|cbrt|floor|ceil|lround|round|fmax|fmin|log1p|expm1|atan2|sin|cos|asinh|acosh|copysign|erf)\b": ("cmath",),
    r"\bstd::vector\b": ("vector",),
    r"\bstd::string\b": ("string",),
    r"\bstd::array\b": ("array",),
    r"\bstd::(unique_ptr|shared_ptr|make_unique|make_shared)\b": ("memory",),
    r"\bstd::(move|forward|pair|swap|exchange|make_pair|declval)\b": ("utility", "algorithm"),
    r"\bstd::(ostringstream|istringstream|stringstream)\b": ("sstream",),
    r"\bstd::function\b": ("functional",),
    r"\bstd::map\b": ("map",),
    r"\bstd::unordered_map\b": ("unordered_map",),
    r"\bstd::(optional|nullopt)\b": ("optional",),
    r"\bstd::(is_same_v|enable_if_t|conditional_t|integral_constant|is_floating_point_v|decay_t)\b": ("type_traits",),
    r"\bstd::(memcpy|memset|strlen|strcmp)\b": ("cstring",),
    r"\bstd::(snprintf|fprintf|fopen)\b": ("cstdio",),
    r"\bstd::atomic\b": ("atomic",),
    r"\bstd::(getenv|abort|strtod|strtol)\b": ("cstdlib",),
}
INCLUDE = re.compile(r'#include\s*[<"]([^>"]+)[>"]')


def project_header(name: str, here: Path) -> Optional[Path]:
    for folder in (here.parent, *SEARCH):
        if (folder / name).is_file():
            return folder / name
    return None


def standard_includes(path: Path, seen: set[Path]) -> set[str]:
    """The headers ``path`` includes that are not the project's, also through project headers."""
    if path in seen:
        return set()
    seen.add(path)
    found: set[str] = set()
    for name in INCLUDE.findall(path.read_text(encoding="utf-8")):
        header = project_header(name, path)
        found |= standard_includes(header, seen) if header is not None else {name}
    return found


def missing_includes(path: Path, root: Path = ROOT) -> list[str]:
    code = re.sub(r"//.*", "", path.read_text(encoding="utf-8"))
    have = standard_includes(path, set())
    return [f"{path.relative_to(root)}: {m.group(0)} without <{headers[0]}>"
            for pattern, headers in DECLARED_IN.items()
            if (m := re.search(pattern, code)) and not have.intersection(headers)]  # fmt: skip


def test_every_cpp_file_includes_what_it_uses() -> None:
    files = sorted(p for p in CPP.rglob("*") if p.suffix in (".hpp", ".cpp"))
    assert len(files) > 30
    assert [line for path in files for line in missing_includes(path)] == []


def test_the_check_sees_a_missing_include(tmp_path: Path) -> None:
    bad = tmp_path / "bad.cpp"
    bad.write_text("#include <vector>\nstd::vector<std::uint64_t> v; // std::sort\n", encoding="utf-8")
    assert missing_includes(bad, root=tmp_path) == ["bad.cpp: std::uint64_t without <cstdint>"]


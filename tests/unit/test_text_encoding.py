"""Every text file the package, the tests and the benchmarks read or write, and every subprocess
whose output they read as text, names its encoding (UTF-8): without it Python uses the locale's
encoding, which differs between machines (a Latin-1 or C locale, another operating system), and
the docs, configs and exports hold non-ASCII text (σ*, τ, ħc). Binary opens ("rb", h5py) and
os.open are not text."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = ("python", "tests", "benchmarks")
#: objects whose .open is not the text open of builtins/pathlib
NOT_TEXT_OPEN = ("os", "h5py", "gzip", "tarfile", "zipfile")


def _opens_text(call: ast.Call) -> bool:
    func = call.func
    if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) and func.value.id in NOT_TEXT_OPEN:
        return False
    mode = (call.args[1:2] if isinstance(func, ast.Name) else call.args[:1]) or [None]
    mode_node = next((k.value for k in call.keywords if k.arg == "mode"), mode[0])
    return not (isinstance(mode_node, ast.Constant) and isinstance(mode_node.value, str) and "b" in mode_node.value)


def unnamed_encodings(path: Path, root: Path = ROOT) -> list[str]:
    """'file:line: call' for each text read/write or text subprocess without encoding=."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not isinstance(node, ast.Call) or any(k.arg == "encoding" for k in node.keywords):
            continue
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
        text_subprocess = name in ("run", "Popen", "check_output") and any(k.arg == "text" for k in node.keywords)
        path_text = name in ("read_text", "write_text") and isinstance(func, ast.Attribute)  # not a local function
        if path_text or text_subprocess or (name == "open" and _opens_text(node)):
            found.append(f"{path.relative_to(root)}:{node.lineno}: {name}")
    return found


def test_every_text_file_and_text_subprocess_names_its_encoding() -> None:
    files = sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))
    assert len(files) > 100
    assert [line for path in files for line in unnamed_encodings(path)] == []


def test_the_check_sees_a_missing_encoding(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "open(p)\nopen(p, 'rb')\nPath(p).read_text()\nPath(p).write_text(s, encoding='utf-8')\n"
        "subprocess.run(c, text=True)\nh5py.File(p)\nos.open(p, 0)\nwith open(p, mode='w') as f: pass\nread_text(p)\n",
        encoding="utf-8",
    )
    assert unnamed_encodings(bad, root=tmp_path) == ["bad.py:1: open", "bad.py:3: read_text", "bad.py:5: run", "bad.py:8: open"]

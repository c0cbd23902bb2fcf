"""relsph.errors.one_line: the one-line form every module's error message takes."""

from relsph.errors import one_line


def test_one_line_collapses_whitespace_and_prefixes_once() -> None:
    assert one_line("bad\n  value\tthere ", "relsph: config: ") == "relsph: config: bad value there"
    assert one_line("relsph: engine: x\ny", "relsph: run: ") == "relsph: engine: x y"
    assert one_line(ValueError("no file"), "relsph: output: ") == "relsph: output: no file"

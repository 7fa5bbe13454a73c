"""The page code: plain ES modules, one per page (no bundler), every function short."""

from __future__ import annotations

import re
from pathlib import Path

from iropro_drake.web import pages

STATIC = Path(pages.__file__).with_name("static")
TEMPLATES = Path(pages.__file__).with_name("templates")
MAX_LINES = 60
STARTS = re.compile(r"\bfunction\b[^(]*\([^)]*\)\s*\{|=>\s*\{")
STRINGS = re.compile(r'"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])*\'|`(?:\\.|[^`\\])*`', re.S)


def function_lengths(source: str) -> list[tuple[int, int]]:
    """(first line, number of lines) of each function and arrow-function body."""
    code = STRINGS.sub(lambda m: re.sub(r"[^\n]", " ", m.group()), source)
    out = []
    for match in STARTS.finditer(code):
        depth, i = 0, match.end() - 1
        while i < len(code):
            depth += {"{": 1, "}": -1}.get(code[i], 0)
            if depth == 0:
                break
            i += 1
        first = code.count("\n", 0, match.start()) + 1
        out.append((first, code.count("\n", match.start(), i) + 1))
    return out


def test_every_page_has_its_own_module_loaded_by_the_entry_point():
    entry = (STATIC / "app.js").read_text()
    names = {p.stem for p in TEMPLATES.glob("*.html") if p.stem != "base"}
    for name in names:
        module = "editor" if name == "action" else name
        assert (STATIC / "js" / f"{module}.js").is_file(), name
        assert f'import("./js/{module}.js")' in entry, name
    assert len(entry.splitlines()) <= MAX_LINES
    assert 'type="module" src="/static/app.js"' in (TEMPLATES / "base.html").read_text()


def test_no_function_is_longer_than_sixty_lines():
    long = []
    for path in sorted(STATIC.rglob("*.js")):
        for first, lines in function_lengths(path.read_text()):
            if lines > MAX_LINES:
                long.append(f"{path.relative_to(STATIC)}:{first} ({lines} lines)")
    assert long == []


def test_the_checker_sees_a_long_function():
    body = "\n".join(f"  x += {i};" for i in range(70))
    assert function_lengths(f"function f() {{\n{body}\n}}\n") == [(1, 72)]
    assert function_lengths("const g = (a) => { return `${a}}`; };") == [(1, 1)]


def test_imports_name_modules_that_exist():
    for path in STATIC.rglob("*.js"):
        for target in re.findall(r'from "(\./[^"]+)"|import\("(\./[^"]+)"\)', path.read_text()):
            name = next(t for t in target if t)
            assert (path.parent / name).resolve().is_file(), f"{path.name} imports {name}"

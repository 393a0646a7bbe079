"""The house's shape: no import circle in the package, no oversized module, no citation of a file
the project does not ship."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "crawler_gym"
MAX_LINES = 600


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _imported(node: ast.Import | ast.ImportFrom, importer: str, is_package: bool, known: set[str]) -> set[str]:
    """The package's modules that ``node`` (in module ``importer``) names.

    ``from a.b import c`` names ``a.b.c`` where that is a module, otherwise ``a.b`` (c is an attribute
    of it). A parent package that Python runs on the way (``a`` for ``import a.b``) is not counted:
    it is not what the importer asked for, and counting it would make every package's
    ``__init__`` part of a circle with its own submodules.
    """
    if isinstance(node, ast.Import):
        return {alias.name for alias in node.names if alias.name in known}
    if node.level:
        base = importer.split(".") if is_package else importer.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        source = ".".join(base + ([node.module] if node.module else []))
    else:
        source = node.module or ""
    targets = set()
    for alias in node.names:
        submodule = f"{source}.{alias.name}"
        if submodule in known:
            targets.add(submodule)
        elif source in known:
            targets.add(source)
    return targets


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports, at module level and inside functions alike."""
    modules = _modules()
    known = set(modules)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        edges: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                edges |= _imported(node, name, path.name == "__init__.py", known)
        graph[name] = edges - {name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as a list of modules (first == last), or None."""
    done: set[str] = set()
    stack: list[str] = []
    on_stack: set[str] = set()

    def visit(module: str) -> list[str] | None:
        stack.append(module)
        on_stack.add(module)
        for target in sorted(graph[module]):
            if target in on_stack:
                return stack[stack.index(target) :] + [target]
            if target not in done:
                cycle = visit(target)
                if cycle:
                    return cycle
        stack.pop()
        on_stack.discard(module)
        done.add(module)
        return None

    for module in sorted(graph):
        if module not in done:
            cycle = visit(module)
            if cycle:
                return cycle
    return None


def test_the_cycle_finder_finds_circles_and_chains() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_the_graph_reads_relative_function_level_and_from_imports() -> None:
    known = {"p", "p.a", "p.b", "p.sub", "p.sub.c"}
    parse = lambda code: ast.parse(code).body[0]  # noqa: E731
    assert _imported(parse("from . import b"), "p.a", False, known) == {"p.b"}
    assert _imported(parse("from ..a import x"), "p.sub.c", False, known) == {"p.a"}
    assert _imported(parse("from .c import x"), "p.sub", True, known) == {"p.sub.c"}
    assert _imported(parse("from p.sub import c, name"), "p.a", False, known) == {"p.sub.c", "p.sub"}
    assert _imported(parse("import p.b, numpy"), "p.a", False, known) == {"p.b"}
    function = ast.parse("def f():\n    from p.b import g\n")
    nodes = [n for n in ast.walk(function) if isinstance(n, ast.ImportFrom)]
    assert _imported(nodes[0], "p.a", False, known) == {"p.b"}


def test_no_import_circle_in_the_package() -> None:
    graph = import_graph()
    assert "crawler_gym.control.geometric" in graph["crawler_gym.control"]  # the graph sees the package
    cycle = find_cycle(graph)
    assert cycle is None, "import circle: " + " -> ".join(cycle or [])


def test_no_module_over_600_lines() -> None:
    sizes = {str(p.relative_to(ROOT)): len(p.read_text(encoding="utf-8").splitlines()) for p in PACKAGE.rglob("*.py")}
    too_long = {path: lines for path, lines in sorted(sizes.items()) if lines > MAX_LINES}
    assert not too_long, f"modules over {MAX_LINES} lines: {too_long}"


# What a user of the project does not have: the authors' design file, notes and shared folders.
OUTSIDE_FILE = re.compile(r"\bDESIGN\.md\b|(?<![\w-])(?<![\w-]/)(?:notes|shared)/")
PROJECT = ("crawler_gym", "tests", "README.md", "DEVELOPERS.md", "docs", "baselines", "evaluate", "train")
TEXT_SUFFIXES = {".py", ".md", ".yml", ".yaml", ".txt", ".toml", ".cfg", ".json"}
GENERATED = "cache"  # evaluate/cache/: cached episodes, not written by anyone


def _project_files() -> list[Path]:
    files = []
    for entry in PROJECT:
        path = ROOT / entry
        candidates = [path] if path.is_file() else sorted(path.rglob("*")) if path.is_dir() else []
        files += [
            p
            for p in candidates
            if p.is_file()
            and p.suffix in TEXT_SUFFIXES
            and GENERATED not in p.relative_to(ROOT).parts
            and p != Path(__file__).resolve()
        ]
    return files


def test_the_pattern_catches_citations_of_outside_files() -> None:
    assert OUTSIDE_FILE.search("see DESIGN.md, section 3")
    assert OUTSIDE_FILE.search("(notes/physics.md)")
    assert OUTSIDE_FILE.search("in shared/paper")
    assert OUTSIDE_FILE.search("../notes/physics.md")
    assert not OUTSIDE_FILE.search("evaluate/paper/notes/x and crawler_gym/shared/y and footnotes/")


def test_nothing_cites_a_file_outside_the_project() -> None:
    citations = []
    for path in _project_files():
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if OUTSIDE_FILE.search(line):
                citations.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not citations, "citations of files outside the project:\n" + "\n".join(citations)


# The wheel holds the library only: the project's workshop (train/, evaluate/) and its tests sit
# beside it in the checkout. A module of the package that read, wrote or defaulted to a repository
# path would work in the checkout and fail from the wheel; one that imported the workshop would not
# import at all. Docstrings and comments may point a reader of the source to the project's guides.
REPOSITORY_PATH = re.compile(r"(?<![\w./-])(?:evaluate|baselines|docs)/")
WORKSHOP = {"train", "evaluate", "tests"}


def _code_strings(tree: ast.AST) -> list[tuple[int, str]]:
    """Every string constant of the code (f-string parts included), docstrings left out."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                docstrings.add(id(first.value))
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings
    ]


def test_the_scan_finds_repository_paths_in_code_not_in_docstrings() -> None:
    tree = ast.parse(
        '"""See docs/x.md."""\nA = "evaluate/results"\ndef f(n):\n    """In baselines/."""\n'
        '    return f"{n} docs/benchmark.md"\nB = ("runs/eval", "/home/me/docs/x", "my_evaluate/y")\n'
    )
    found = [(line, text) for line, text in _code_strings(tree) if REPOSITORY_PATH.search(text)]
    assert found == [(2, "evaluate/results"), (5, " docs/benchmark.md")]


def test_no_module_of_the_package_names_a_repository_path() -> None:
    named = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        where = path.relative_to(ROOT)
        named += [f"{where}:{line}: {text!r}" for line, text in _code_strings(tree) if REPOSITORY_PATH.search(text)]
    assert not named, "repository paths in the package's code:\n" + "\n".join(named)


def test_nothing_in_the_package_imports_the_workshop_or_the_tests() -> None:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if (isinstance(node, ast.ImportFrom) and not node.level)
                else []
            )
            found += [f"{path.relative_to(ROOT)}:{node.lineno}: {n}" for n in names if n.split(".")[0] in WORKSHOP]
    assert not found, "the package imports the workshop:\n" + "\n".join(found)

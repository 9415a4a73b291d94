"""The house's shape, checked from the source with ``ast``: no import circles anywhere, imports run
one way (from the commands and the UI down to the runs, the labs and the rendering, and from the
tutor down to the algorithms, the envs and the calculators), and at most six floors of modules
importing modules inside tutor/.

An import counts wherever it stands (module level or inside a function: a lazy import is still a
dependency); one under ``if TYPE_CHECKING:`` does not (it never runs). The commands that
`tutor` loads by name (``tutor.cli.main.LAZY_SUBAPPS``) and the widgets the chapters load by name
(``tutor.tui.widgets.registry``) hang from their tables, not from an import.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("tutor", "chapters", "algorithms", "calculators", "mini_envs")

#: Layers, top first: a module may import its own layer's modules or any layer below, never one
#: above. Inside tutor/ the rooms are layers too: the commands over the UI over the labs over the
#: runs over the rendering and the learner's saved progress.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("tutor.__main__",),
    ("tutor.cli",),
    ("tutor.tui.app",),
    ("tutor.tui.screens",),
    ("tutor.tui.widgets", "tutor.tui"),
    ("tutor.labs",),
    ("tutor.runs",),
    ("tutor.render", "tutor.progress", "tutor"),
    ("chapters",),
    ("algorithms",),
    ("calculators", "mini_envs"),
)
MAX_FLOORS = 6


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _imports(tree: ast.AST):
    """Every import node of ``tree`` outside ``if TYPE_CHECKING:`` blocks."""
    for node in ast.iter_child_nodes(tree):
        if _type_checking(node):
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        yield from _imports(node)


def _resolve(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


@cache
def edges() -> dict[str, frozenset[str]]:
    out = {}
    for module, path in MODULES.items():
        is_package = path.name == "__init__.py"
        base = module if is_package else module.rpartition(".")[0]
        deps = set()
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            else:
                prefix = node.module or ""
                if node.level:
                    parts = base.split(".")[: len(base.split(".")) - node.level + 1]
                    prefix = ".".join(parts + ([node.module] if node.module else []))
                names = [f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in MODULES else prefix
                         for a in node.names]
            deps.update(d for d in map(_resolve, names) if d and d != module)
        out[module] = frozenset(deps)
    return out


def _layer(module: str) -> int:
    best = None
    for i, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            inside = module == prefix or module.startswith(prefix + ".")
            if inside and (best is None or len(prefix) > best[1]):
                best = (i, len(prefix))
    assert best is not None, f"{module} is in no layer"
    return best[0]


def cycles() -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    graph, index, low, stack, on, found, counter = edges(), {}, {}, [], set(), [], [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def longest_chain(prefix: str = "tutor") -> list[str]:
    """The longest chain of modules under ``prefix`` each importing the next (a package whose
    ``__init__`` imports nothing is no floor)."""
    graph = edges()

    def counts(m: str) -> bool:
        if not (m == prefix or m.startswith(prefix + ".")):
            return False
        return not (MODULES[m].name == "__init__.py" and not graph[m])

    @cache
    def chain(m: str) -> tuple[str, ...]:
        below = [chain(d) for d in graph[m] if counts(d)]
        return (m, *max(below, key=len, default=()))

    return list(max((chain(m) for m in graph if counts(m)), key=len))


def test_no_import_circle_anywhere():
    assert cycles() == []


def test_imports_run_one_way():
    upward = [(m, d) for m, deps in edges().items() for d in deps if _layer(d) < _layer(m)]
    assert upward == []


def test_tutor_has_at_most_six_floors():
    chain = longest_chain()
    assert len(chain) <= MAX_FLOORS, " -> ".join(chain)


def test_the_checker_sees_a_circle_and_a_lazy_import(tmp_path):
    # the checker itself: a function-level import counts, a TYPE_CHECKING one does not
    code = "def f():\n    import tutor.cli.main\nif TYPE_CHECKING:\n    import tutor.tui.app\n"
    found = [ast.unparse(n) for n in _imports(ast.parse(code))]
    assert found == ["import tutor.cli.main"]


# --- docs/architecture.md's module table, kept true ---------------------------------------------
TABLE_START, TABLE_END = "<!-- modules: start -->", "<!-- modules: end -->"


def module_table() -> str:
    """Every module of the tree: its lines (``wc -l``) and its one job (its docstring's first
    line), package by package."""
    rows = ["| module | lines | its job |", "|---|---:|---|"]
    for _module, path in sorted(MODULES.items(), key=lambda kv: str(kv[1])):
        text = path.read_text(encoding="utf-8")
        doc = ast.get_docstring(ast.parse(text)) or ""
        if path.name == "__init__.py" and not doc:
            continue
        job = doc.strip().split("\n\n")[0].replace("\n", " ").replace("|", "\\|")
        rows.append(f"| `{path.relative_to(ROOT)}` | {len(text.splitlines())} | {job} |")
    return "\n".join(rows)


def test_every_module_says_its_job_in_its_first_docstring_line():
    silent = [m for m, p in MODULES.items()
              if p.name != "__init__.py" and not ast.get_docstring(ast.parse(p.read_text()))]
    assert silent == []


def test_the_architecture_doc_lists_every_module_as_it_is():
    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    shown = doc.split(TABLE_START)[1].split(TABLE_END)[0].strip()
    assert shown == module_table(), ("docs/architecture.md is out of date: "
                                     "python tests/test_architecture.py --write")


if __name__ == "__main__":
    import sys

    if "--write" in sys.argv:
        path = ROOT / "docs" / "architecture.md"
        head, rest = path.read_text(encoding="utf-8").split(TABLE_START)
        tail = rest.split(TABLE_END)[1]
        path.write_text(f"{head}{TABLE_START}\n{module_table()}\n{TABLE_END}{tail}",
                        encoding="utf-8")
    print(" -> ".join(longest_chain()), f"({len(longest_chain())} floors)")


def _docstrings(tree: ast.AST) -> set[int]:
    """ids of the string constants that are docstrings (a module's, a class's, a function's)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                found.add(id(body[0].value))
    return found


def test_no_env_id_is_typed_outside_the_catalog():
    """mini_envs.catalog is the one list of our envs: code names them through its constants (a
    docstring may mention one, as prose)."""
    import re

    env_id = re.compile(r"mini_envs/\w+-v\d")
    typed = []
    for module, path in MODULES.items():
        if module == "mini_envs.catalog":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        prose = _docstrings(tree)
        typed += [f"{path.relative_to(ROOT)}:{node.lineno}" for node in ast.walk(tree)
                  if isinstance(node, ast.Constant) and isinstance(node.value, str)
                  and id(node) not in prose and env_id.search(node.value)]
    assert typed == []

"""The architecture holds: the stage packages only import downwards, no private name or
private module is used across packages, imports are at module level (except the heavy or
optional modules), and the code and docs cite the thesis and the repository, not the
tickets and briefs they were written from.

The checks parse the sources with ``ast`` (nothing is imported) and print every violation
as ``path:line: message``. One test first runs every checker on a small synthetic tree
with known violations, so a checker that silently finds nothing fails too.
"""

from __future__ import annotations

import ast
import subprocess
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# The code under the import rules: the pipeline packages and the part generators (tests
# may reach into any stage, and import lazily, to test it).
SOURCE_DIRS = ("pipeline", "parts")

# A module may import from its own stage and from any stage of a lower rank. Stages of
# the same rank are siblings and must not import each other.
STAGE_RANK = {
    "core": 0,
    "model": 1,
    "parts": 2,
    "design": 3,
    "dynamics": 4,
    "stability": 5,
    "strength": 5,
    "sim3d": 5,
    "assembly": 5,
    "fabrication": 5,
    "report": 6,
    "cli": 7,
}

# (importing stage, imported stage) pairs of siblings that are allowed, with the reason.
# Empty: stability, strength and sim3d each depend only on the stages below them, and what
# combines their results (the gate with the stress verdict, the report) lives in report or
# cli. The one sibling import found, sim3d.compare3d taking the maps' version constant for
# its cache key, is a constant to move down (next to the engine versions), not a reason
# for sim3d to depend on stability.
ALLOWED_SIBLING_IMPORTS: dict[tuple[str, str], str] = {}

# Imported inside functions on purpose: slow to import or needed by one command only.
LAZY_IMPORT_ALLOWED = frozenset({"mujoco", "dask", "distributed", "skfem", "tetgen"})


@dataclass(frozen=True)
class ImportSite:
    """One imported module (and, for ``from M import a, b``, the names taken from it)."""

    path: str           # repository-relative file path
    line: int
    importer: str       # dotted name of the importing module
    module: str         # dotted name of the imported module (relative imports resolved)
    names: tuple[str, ...]
    in_function: bool


@dataclass(frozen=True)
class PrivateAccess:
    """``alias._name`` where ``alias`` is a module bound by an import."""

    path: str
    line: int
    importer: str
    module: str
    name: str


def module_name(root: Path, path: Path) -> str:
    """Dotted module name of a source file under ``root`` (``a/b/__init__.py`` -> ``a.b``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def source_files(root: Path) -> list[Path]:
    return sorted(p for d in SOURCE_DIRS if (root / d).is_dir()
                  for p in (root / d).rglob("*.py"))


def stage_of(module: str) -> str | None:
    """The stage of a project module, None for a third-party or standard module.

    ``pipeline`` itself (the package root, holding only the version) counts as core."""
    head, _, rest = module.partition(".")
    if head == "parts":
        return "parts"
    if head != "pipeline":
        return None
    stage = rest.partition(".")[0]
    return stage if stage in STAGE_RANK else "core"


def package_of(module: str) -> str:
    """``parts``, ``pipeline.<stage>`` (``pipeline.model`` is one) or ``pipeline``."""
    pieces = module.split(".")
    return "parts" if pieces[0] == "parts" else ".".join(pieces[:2])


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


class _Collector(ast.NodeVisitor):
    """Every import of one file (with whether it sits in a function) and every
    ``module_alias._private`` attribute access."""

    def __init__(self, path: str, importer: str, is_package: bool, known: set[str]):
        self.path, self.importer, self.known = path, importer, known
        self.package = importer if is_package else importer.rpartition(".")[0]
        self.imports: list[ImportSite] = []
        self.private_accesses: list[PrivateAccess] = []
        self.aliases: dict[str, str] = {}     # local name -> module it is bound to
        self._depth = 0

    def _function(self, node):
        self._depth += 1
        self.generic_visit(node)
        self._depth -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = visit_Lambda = _function

    def _add(self, node, module, names):
        self.imports.append(ImportSite(self.path, node.lineno, self.importer, module,
                                       tuple(names), self._depth > 0))

    def visit_Import(self, node):
        for a in node.names:
            self._add(node, a.name, ())
            if a.asname:
                self.aliases[a.asname] = a.name
            else:
                self.aliases[a.name.partition(".")[0]] = a.name.partition(".")[0]

    def visit_ImportFrom(self, node):
        if node.level:
            base = self.package.split(".")
            base = base[:len(base) - (node.level - 1)]
            module = ".".join(base + ([node.module] if node.module else []))
        else:
            module = node.module
        plain = []
        for a in node.names:
            sub = f"{module}.{a.name}"
            if sub in self.known:     # `from pipeline.sim3d import mjcf` imports a module
                self._add(node, sub, ())
                self.aliases[a.asname or a.name] = sub
            else:
                plain.append(a.name)
        if plain:
            self._add(node, module, plain)

    def visit_Attribute(self, node):
        chain, n = [node.attr], node.value
        while isinstance(n, ast.Attribute):
            chain.append(n.attr)
            n = n.value
        if isinstance(n, ast.Name) and n.id in self.aliases:
            dotted = [self.aliases[n.id], *reversed(chain)]
            # the longest prefix that is a module; the next attribute is what is used from it
            for k in range(len(dotted), 0, -1):
                mod = ".".join(dotted[:k])
                if mod in self.known and k < len(dotted):
                    if is_private(dotted[k]):
                        self.private_accesses.append(PrivateAccess(
                            self.path, node.lineno, self.importer, mod, dotted[k]))
                    break
            # visit nothing below: the chain has been handled as a whole
            return
        self.generic_visit(node)


@dataclass
class Tree:
    imports: list[ImportSite]
    private_accesses: list[PrivateAccess]


def scan(root: Path) -> Tree:
    files = source_files(root)
    known = {module_name(root, p) for p in files}
    tree = Tree([], [])
    for p in files:
        rel = p.relative_to(root).as_posix()
        c = _Collector(rel, module_name(root, p), p.name == "__init__.py", known)
        c.visit(ast.parse(p.read_text(encoding="utf-8"), filename=rel))
        tree.imports += c.imports
        tree.private_accesses += c.private_accesses
    return tree


def upward_imports(tree: Tree) -> list[str]:
    """(a) An import of a higher stage, or of a sibling stage not in the allow-list."""
    out = []
    for s in tree.imports:
        src, dst = stage_of(s.importer), stage_of(s.module)
        if dst is None or dst == src:
            continue
        if STAGE_RANK[dst] > STAGE_RANK[src]:
            why = f"{src} imports {s.module} of the higher stage {dst}"
        elif STAGE_RANK[dst] == STAGE_RANK[src] and (src, dst) not in ALLOWED_SIBLING_IMPORTS:
            why = f"{src} imports {s.module} of its sibling stage {dst}"
        else:
            continue
        out.append(f"{s.path}:{s.line}: {why}")
    return out


def private_imports(tree: Tree) -> list[str]:
    """(b) A private name, or a name from a private module, taken from another package."""
    out = []
    for s in tree.imports:
        if stage_of(s.module) is None or package_of(s.module) == package_of(s.importer):
            continue
        inner = s.module.split(".")[len(package_of(s.module).split(".")):]
        hidden = [p for p in inner if is_private(p)]
        if hidden:
            out.append(f"{s.path}:{s.line}: imports the private module {s.module} "
                       f"of {package_of(s.module)}")
        for n in s.names:
            if is_private(n):
                out.append(f"{s.path}:{s.line}: imports the private name {n} from {s.module}")
    for a in tree.private_accesses:
        if stage_of(a.module) is not None and package_of(a.module) != package_of(a.importer):
            out.append(f"{a.path}:{a.line}: uses the private name {a.module}.{a.name}")
    return out


def function_level_imports(tree: Tree) -> list[str]:
    """(c) An import inside a function of anything but the allow-listed heavy modules."""
    return [f"{s.path}:{s.line}: imports {s.module} inside a function"
            for s in tree.imports
            if s.in_function and s.module.partition(".")[0] not in LAZY_IMPORT_ALLOWED]


# (d) References to tickets and to the briefs the work was written from (the thesis and
# the documents in the repository are what to cite). The pattern is built from pieces so
# that this file does not match it.
_TICKET = "iss" + "ue [0-9]"
_CONTRACT = "CONTRACT" + "_ISSUE"
_BRIEF = "FAC" + "TS (section|§ ?[0-9]|[0-9])"
FORBIDDEN_REFERENCES = "|".join((_TICKET, _CONTRACT, _BRIEF))
REFERENCE_PATHS = ("pipeline", "parts", "tests", "docs", "README.md")


def forbidden_references(root: Path) -> list[str]:
    r = subprocess.run(["git", "grep", "--untracked", "-n", "-I", "-i", "-E",
                        FORBIDDEN_REFERENCES, "--", *REFERENCE_PATHS],
                       cwd=root, capture_output=True, text=True)
    assert r.returncode in (0, 1), f"git grep failed: {r.stderr}"
    return r.stdout.splitlines()


# --- the checkers on a synthetic tree ------------------------------------------------------

SYNTHETIC = {
    "pipeline/__init__.py": "",
    "pipeline/model.py": "from pipeline.core import errors\n",
    "pipeline/core/__init__.py": "",
    "pipeline/core/errors.py": "_hidden = 1\n",
    "pipeline/dynamics/__init__.py": "",
    "pipeline/dynamics/_engine.py": "",
    "pipeline/dynamics/gait.py": """\
        from . import _engine
        from pipeline.core.errors import _hidden
        import pipeline.core.errors as err
        def f():
            import mujoco
            import numpy
            from pipeline.stability.maps import compute_maps
            return err._hidden, err.__name__
        """,
    "pipeline/design/__init__.py": "",
    "pipeline/design/bom.py": "",
    "pipeline/strength/__init__.py": "",
    "pipeline/strength/stress.py": "from pipeline.sim3d import mjcf\n",
    "pipeline/sim3d/__init__.py": "",
    "pipeline/sim3d/mjcf.py": "from pipeline.dynamics._engine import x\n",
    "parts/__init__.py": "",
    "parts/foot.py": "from ._geom import box\nfrom pipeline.dynamics import gait\n",
    "parts/_geom.py": "",
    "docs/notes.md": "see " + _TICKET.replace("[0-9]", "7") + "\n",
}


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    root = tmp_path_factory.mktemp("tree")
    for rel, text in SYNTHETIC.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(textwrap.dedent(text))
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    return root


def test_checkers_find_violations_in_a_synthetic_tree(synthetic):
    tree = scan(synthetic)
    assert upward_imports(tree) == [
        "parts/foot.py:2: parts imports pipeline.dynamics.gait of the higher stage dynamics",
        "pipeline/dynamics/gait.py:7: dynamics imports pipeline.stability.maps of the higher stage "
        "stability",
        "pipeline/strength/stress.py:1: strength imports pipeline.sim3d.mjcf of its sibling stage sim3d",
    ]
    assert private_imports(tree) == [
        "pipeline/dynamics/gait.py:2: imports the private name _hidden from pipeline.core.errors",
        "pipeline/sim3d/mjcf.py:1: imports the private module pipeline.dynamics._engine "
        "of pipeline.dynamics",
        "pipeline/dynamics/gait.py:8: uses the private name pipeline.core.errors._hidden",
    ]
    assert function_level_imports(tree) == [
        "pipeline/dynamics/gait.py:6: imports numpy inside a function",
        "pipeline/dynamics/gait.py:7: imports pipeline.stability.maps inside a function",
    ]
    assert forbidden_references(synthetic) == ["docs/notes.md:1:see " + "iss" + "ue 7"]


# --- the repository ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def repo_tree():
    return scan(REPO)


def _check(violations: list[str], what: str) -> None:
    """Fail listing every violation once, as ``path:line: message``."""
    if violations:
        pytest.fail(f"{len(violations)} {what}:\n" + "\n".join(violations), pytrace=False)


def test_imports_go_downwards(repo_tree):
    _check(upward_imports(repo_tree), "upward or sibling imports")


def test_no_private_names_across_packages(repo_tree):
    _check(private_imports(repo_tree), "private names used across packages")


def test_imports_are_at_module_level(repo_tree):
    _check(function_level_imports(repo_tree),
           f"function-level imports (allowed: {', '.join(sorted(LAZY_IMPORT_ALLOWED))})")


def test_no_ticket_or_brief_references():
    _check(forbidden_references(REPO), "ticket or brief references")

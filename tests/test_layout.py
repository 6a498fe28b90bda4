"""The house rules of docs/layout.md: one direction of imports (kernels <- problems <- the
algorithms' harness <- their drivers <- the registered algorithms <- the one worker <-
realtime <- the judges <- the benchmark's store <- its experiments and sim <- its workers <-
its orchestration <- report <- commands), no cycle, nothing importing the public API from
inside, no file over 350 lines and no function over 80.  Every import counts: module-level,
inside a function and under ``TYPE_CHECKING``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "gfobench"
#: a module may import from its own layer and the ones before it; a module is in the
#: first layer that names it or a package above it
LAYERS = [
    {"gfobench.kernels"},  # the compiled numerics: their own layer, importing no other room
    {"gfobench.errors", "gfobench.version", "gfobench.threads"},
    {"gfobench.problems", "gfobench.certificate"},
    {"gfobench.algorithms.base", "gfobench.algorithms.result", "gfobench.algorithms.claims",
     "gfobench.algorithms.arguments", "gfobench.algorithms.alarm"},  # the harness
    {"gfobench.algorithms.drivers"},  # the Python drivers of the kernels
    {"gfobench.algorithms"},  # the registry and the registered algorithms
    {"gfobench.algorithms.worker"},  # a solve in a process under the alarm; isolate=True
    {"gfobench.realtime"},
    {"gfobench.reliability"},  # the judges: verify, the references, the fuzz
    {"gfobench.bench.store"},  # schemas, journaled tables, run directory, metadata
    {"gfobench.bench", "gfobench.sim"},  # the experiments: they take a row source
    {"gfobench.bench.workers"},  # the bench's requests on the one worker; dask
    {"gfobench.bench.orchestrate",  # the whole run: experiments on workers, into the store
     "gfobench.bench.fuzz_run"},  # the fuzz's run: the fuzz's workers, into the store
    {"gfobench.report"},
    {"gfobench.commands"},  # cli.py (the entry point) and one module per subcommand
]
MAX_LINES = 350
MAX_FUNCTION_LINES = 80
#: over a limit today, each with its reason; the list only shrinks
OVER: dict[str, str] = {}
#: modules whose job is the public API itself: bench/public_calls.py times its calls
PUBLIC_API_USERS = {"gfobench.bench.public_calls"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _layer(module: str) -> int:
    """The layer of the most specific room that holds ``module``."""
    best, length = -1, -1
    for i, group in enumerate(LAYERS):
        for g in group:
            if (module == g or module.startswith(g + ".")) and len(g) > length:
                best, length = i, len(g)
    assert best >= 0, f"{module} is in no layer"
    return best


def _imports(path: Path) -> set[str]:
    """Every gfobench module ``path`` imports, wherever the import stands: ``from P import
    name`` is submodule P.name where there is one, else P (``gfobench``: the public API)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in MODULES else node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m == "gfobench" or m.startswith("gfobench.")}


def test_imports_go_one_way_and_never_to_the_public_api():
    for name, path in MODULES.items():
        if name == "gfobench":
            continue
        for target in _imports(path):
            assert target in MODULES, f"{name} imports {target}, which is no module"
            if target == "gfobench" and name in PUBLIC_API_USERS:
                continue
            assert target != "gfobench", f"{name} imports the public API (gfobench)"
            assert _layer(target) <= _layer(name), f"{name} imports upward: {target}"


def test_the_public_api_stands_below_the_benchmark():
    """``gfobench/__init__.py`` imports no room of the benchmark, the report or the command
    (``isolate=True`` runs on algorithms/worker/), so bench/public_calls.py may time it."""
    for target in _imports(SRC / "__init__.py"):
        assert _layer(target) < _layer("gfobench.bench.store"), f"gfobench imports {target}"


def test_the_harness_imports_no_algorithm_and_the_drivers_no_registered_one():
    assert _layer("gfobench.algorithms.base") < _layer("gfobench.algorithms.drivers.newton")
    assert _layer("gfobench.algorithms.drivers.newton") < _layer("gfobench.algorithms.liu_li")
    assert _layer("gfobench.algorithms.liu_li") == _layer("gfobench.algorithms")


def test_no_import_cycle():
    graph = {name: {t for t in _imports(path) if t in MODULES and t != name}
             for name, path in MODULES.items()}
    state: dict[str, int] = {}

    def visit(n: str, stack: list[str]) -> None:
        state[n] = 1
        for d in graph[n]:
            if d.startswith(n + "."):
                continue  # a package importing its own submodules
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack + [n, d]))
            if d not in state:
                visit(d, stack + [n])
        state[n] = 2

    for n in graph:
        if n not in state:
            visit(n, [])


def _where(path: Path) -> str:
    return path.relative_to(SRC).as_posix()


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=_where)
def test_no_module_is_a_warehouse(path):
    if _where(path) not in OVER:
        assert len(path.read_text().splitlines()) <= MAX_LINES


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=_where)
def test_no_function_is_a_warehouse(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            lines = node.end_lineno - node.lineno + 1
            if f"{_where(path)}:{node.name}" not in OVER:
                assert lines <= MAX_FUNCTION_LINES, f"{node.name}: {lines} lines"


def test_every_exception_is_still_over_its_limit():
    """An entry of OVER that no longer needs to be there is struck off."""
    for key in OVER:
        file, _, fn = key.partition(":")
        text = (SRC / file).read_text()
        if not fn:
            assert len(text.splitlines()) > MAX_LINES, key
            continue
        sizes = [n.end_lineno - n.lineno + 1 for n in ast.walk(ast.parse(text))
                 if isinstance(n, ast.FunctionDef) and n.name == fn]
        assert sizes and max(sizes) > MAX_FUNCTION_LINES, key


def test_one_worker_starts_the_processes():
    """Every solve in a process of its own goes through the one worker
    (algorithms/worker/process.py): no other module picks a start method or starts a
    Process."""
    starters = set()
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in ("get_context", "Process"):
                starters.add(name)
    assert starters == {"gfobench.algorithms.worker.process"}

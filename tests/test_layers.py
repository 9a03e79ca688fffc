"""The layers of the testbed hold: import-linter's contracts (pyproject.toml), no circle between modules,
and project imports at the top of each module.

scenarios > agents > sim | learners > models > common; learners see arrays only (no models, sim,
agents or scenarios); common imports nothing of the testbed.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("common", "models", "learners", "sim", "agents", "scenarios")
#: in-function imports of the testbed's own modules that stay lazy, and why
LAZY_IMPORTS = {
    # LWPR is optional in the pool: a stand-in module replaces it in tests (tests/learners/test_forward_eval.py)
    "learners/forward_pool.py",
    # python -m scenarios: the entry point imports the CLI when run
    "scenarios/__main__.py",
}


def _lint(cwd: Path, config: Path) -> subprocess.CompletedProcess:
    code = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    return subprocess.run([sys.executable, "-c", code, "--config", str(config), "--no-cache"], cwd=cwd,
                          capture_output=True, text=True, env={"PYTHONPATH": str(cwd), "PATH": ""}, timeout=300)


def test_import_contracts_are_kept():
    result = _lint(ROOT, ROOT / "pyproject.toml")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


def test_the_contracts_fail_when_a_learner_imports_sim(tmp_path):
    """The same contracts on a copy of the package skeleton where one learner imports the simulator."""
    for pkg in PACKAGES:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text('"""stand-in"""\n')
    (tmp_path / "sim" / "run.py").write_text("import common\n")
    (tmp_path / "learners" / "leaky.py").write_text("from sim import run\n")
    config = tmp_path / "pyproject.toml"
    text = (ROOT / "pyproject.toml").read_text()
    config.write_text(text[text.index("[tool.importlinter]"):])
    result = _lint(tmp_path, config)
    assert result.returncode != 0
    assert "learners.leaky -> sim" in result.stdout, result.stdout


def _module_cycles(packages=PACKAGES) -> list[list[str]]:
    graph = grimp.build_graph(*packages, include_external_packages=False, cache_dir=None)
    modules = sorted(graph.modules)
    index, low, on_stack, stack, cycles, counter = {}, {}, set(), [], [], [0]

    def strongconnect(v):
        # Tarjan's strongly connected components, iteratively deep enough for this graph
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.find_modules_directly_imported_by(v)):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in modules:
        if v not in index:
            strongconnect(v)
    return cycles


def test_no_module_imports_itself_through_others():
    cycles = _module_cycles()
    assert cycles == [], f"modules that import each other in a loop: {cycles}"


def test_the_circle_check_finds_two_modules_that_import_each_other(tmp_path, monkeypatch):
    pkg = tmp_path / "circlepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from circlepkg import b\n")
    (pkg / "b.py").write_text("from circlepkg import a\n")
    (pkg / "c.py").write_text("from circlepkg import a\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert _module_cycles(("circlepkg",)) == [["circlepkg.a", "circlepkg.b"]]


def _lazy_project_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if id(node) in top or not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.ImportFrom):
            names = [("." * node.level) + (node.module or "")]
        else:
            names = [a.name for a in node.names]
        if any(n.startswith(".") or n.split(".")[0] in PACKAGES for n in names):
            found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    return found


@pytest.mark.parametrize("package", PACKAGES)
def test_project_imports_are_at_the_top_of_each_module(package):
    lazy = []
    for path in sorted((ROOT / package).rglob("*.py")):
        if str(path.relative_to(ROOT)) not in LAZY_IMPORTS:
            lazy += _lazy_project_imports(path)
    assert lazy == [], "imports of the testbed inside functions (move them to the top):\n" + "\n".join(lazy)


def test_the_lazy_import_check_sees_an_import_in_a_function(tmp_path):
    module = tmp_path / "m.py"
    module.write_text(textwrap.dedent("""
        import numpy

        def f():
            from sim.run import Run
            import json
            return Run, json
    """))
    global ROOT
    saved, ROOT = ROOT, tmp_path
    try:
        assert [line.split(": ", 1)[1] for line in _lazy_project_imports(module)] == ["from sim.run import Run"]
    finally:
        ROOT = saved


@pytest.mark.parametrize("module", ["agents.grasp", "agents.imitation", "sim.scenes.grasp", "scenarios.grasp"])
def test_importing_any_layer_first_selects_headless_rendering(module):
    """MuJoCo picks its OpenGL backend when it is first imported: whichever module a user imports first,
    the testbed's default (EGL) must be in place by then."""
    code = textwrap.dedent(f"""
        import os, sys
        seen = []
        class Watch:  # notes MUJOCO_GL at the moment MuJoCo is first imported
            def find_spec(self, name, path=None, target=None):
                if name == "mujoco" and not seen:
                    seen.append(os.environ.get("MUJOCO_GL"))
        sys.meta_path.insert(0, Watch())
        import {module}
        print(seen[0] if seen else "never")
    """)
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["PYTHONPATH"] = str(ROOT)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "egl"

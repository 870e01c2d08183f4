"""Package-level properties: fast import, the curated API, the result interface, and the rule
that presentation imports point up only through ``plot()`` (an AST check, in the spirit of
python-control's docstring and kwargs tests)."""

from __future__ import annotations

import ast
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import stickslip
from stickslip._result import RESULT_METHODS, Result

PACKAGE = Path(stickslip.__file__).parent
#: modules a plots module may import at run time: leaves with no computation
PLOT_RUNTIME_IMPORTS = {"stickslip.vocabulary", "stickslip._codes", "stickslip.errors",
                        "stickslip._io"}
#: presentation layers that may import plots anywhere (they only present)
PRESENTERS = ("cli", "report")
#: methods through which a result hands off to plots
HANDOFF_METHODS = {"plot", "save_figures"}


def _modules() -> list[tuple[str, ast.Module]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        out.append((name, ast.parse(path.read_text(encoding="utf-8"))))
    return out


def _absolute(module: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")  # a package's __init__ comes as "pkg.__init__"
    base = base[: len(base) - node.level]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str, tree: ast.Module):
    """(imported module, node, enclosing function name or None, under TYPE_CHECKING)."""

    def visit(node, function, type_checking):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for grand in child.body:
                    yield from visit_one(grand, function, True)
                for grand in child.orelse:
                    yield from visit_one(grand, function, type_checking)
                continue
            yield from visit_one(child, function, type_checking)

    def visit_one(child, function, type_checking):
        if isinstance(child, ast.Import):
            for alias in child.names:
                yield alias.name, child, function, type_checking
        elif isinstance(child, ast.ImportFrom):
            target = _absolute(module, child)
            yield target, child, function, type_checking
            for alias in child.names:  # "from .. import plots" names a module too
                yield f"{target}.{alias.name}", child, function, type_checking
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield from visit(child, function or child.name, type_checking)
        elif not isinstance(child, (ast.Import, ast.ImportFrom)):
            yield from visit(child, function, type_checking)

    # a package's __init__ resolves relative imports from itself
    yield from visit(tree, None, False)


def _package_aware(name: str, tree: ast.Module) -> str:
    return name + ".__init__" if (PACKAGE.parent / Path(*name.split("."))).is_dir() else name


def test_import_does_not_load_numba_or_matplotlib():
    code = ("import sys, stickslip; p = stickslip.Parameters.nominal(); "
            "print('numba' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]


def test_public_api_is_one_list_and_resolves():
    stub = ast.parse((PACKAGE / "__init__.pyi").read_text(encoding="utf-8"))
    names = [a.asname or a.name for node in stub.body if isinstance(node, ast.ImportFrom)
             for a in node.names]
    assert len(names) == len(set(names)), "a name is exported twice"
    assert sorted(names) == stickslip.__all__
    for name in stickslip.__all__:
        value = getattr(stickslip, name)
        assert value is not None
        if inspect.isclass(value) or inspect.isfunction(value):
            assert value.__module__.startswith("stickslip"), name
    assert stickslip.__version__ not in ("", "0+unknown")  # from the installed metadata
    assert (PACKAGE / "py.typed").is_file()


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        stickslip.nope  # noqa: B018


RESULT_TYPES = ["Trajectory", "Equilibria", "EquilibriumBranch", "CycleBranch",
                "BifurcationDiagram", "SweepResult", "SweepMap", "StudyResult", "FitResult",
                "RecordAnalysis", "ExperimentalDiagram", "SteadyStateComparison",
                "ConditionResults", "NaturalModes", "StartupStudy"]


@pytest.mark.parametrize("name", RESULT_TYPES)
def test_every_result_offers_the_same_interface(name):
    cls = getattr(stickslip, name)
    for method in RESULT_METHODS:
        assert callable(getattr(cls, method, None)), f"{name} has no {method}()"
    plot = inspect.signature(cls.plot)
    assert list(plot.parameters)[:2] == ["self", "path"], f"{name}.plot(path=None, ...)"
    assert plot.parameters["path"].default is None
    assert issubclass(cls, Result)  # runtime-checkable protocol: the five methods exist


def test_plots_never_compute_and_results_only_hand_off():
    problems = []
    for module, tree in _modules():
        resolved = _package_aware(module, tree)
        in_plots = module.startswith("stickslip.plots")
        presenter = any(module.startswith(f"stickslip.{p}") for p in PRESENTERS)
        for target, node, function, type_checking in _imports(resolved, tree):
            where = f"{module}:{node.lineno}"
            if target.split(".")[0] == "matplotlib" and not type_checking:
                if not in_plots and module != "stickslip.report.reproduce":
                    problems.append(f"{where} imports matplotlib outside plots/")
                elif in_plots and function is None:
                    problems.append(f"{where} imports matplotlib at module level")
            if not target.startswith("stickslip"):
                continue
            if in_plots:
                if (not target.startswith("stickslip.plots") and not type_checking
                        and target not in PLOT_RUNTIME_IMPORTS
                        and not any(target.startswith(f"{m}.") for m in PLOT_RUNTIME_IMPORTS)):
                    problems.append(f"{where} (plots) imports {target} at run time")
            elif target.startswith("stickslip.plots") and not presenter:
                if function not in HANDOFF_METHODS:
                    problems.append(f"{where} imports {target} outside plot()/save_figures()")
    assert not problems, "\n".join(problems)


def test_no_module_imports_a_private_name_across_packages():
    """Private names (leading underscore) stay inside their package; the package-private
    modules ``_io``, ``_progress``, ``_codes``, ``_result``, ``_compat`` are shared by design."""
    shared = {"_io", "_progress", "_codes", "_result", "_compat", "_compiled", "_version",
              "_kernel", "_common", "_samples", "_regime"}
    problems = []
    for module, tree in _modules():
        resolved = _package_aware(module, tree)
        package = module.split(".")[1] if module.count(".") else ""
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            target = _absolute(resolved, node)
            parts = target.split(".")
            if len(parts) < 2 or parts[0] != "stickslip":
                continue
            for alias in node.names:
                if alias.name.startswith("_") and alias.name not in shared and \
                        not alias.name.startswith("__") and parts[1] != package:
                    problems.append(f"{module}:{node.lineno} imports {target}.{alias.name}")
    assert not problems, "\n".join(problems)

"""Ground truth (`world.truth`) is read only to measure metrics and set up trials.

The convention (docs/ARCHITECTURE.md): outside devstages/sim and tests, `.truth` may be read only
inside functions whose name starts with one of ALLOWED_PREFIXES (a nested function or lambda
counts as inside its enclosing function). The check is on the syntax tree, like
test_layering.py, and sees the ways round a plain `world.truth`: `getattr(x, "truth")`,
`operator.attrgetter("truth")`, `vars(x)["truth"]`, an alias made inside a metric function and
used outside it (`self._truth = world.truth`), a metric function that returns the truth object
itself, and one that hands it to a function that is not a metric or set-up function.
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "devstages"
EXEMPT_FOLDERS = ("sim",)
ALLOWED_PREFIXES = ("_measure", "measure", "_score", "score", "_setup_trial", "setup_trial")
TRUTH = "truth"


def _allowed_name(name: str) -> bool:
    return name.startswith(ALLOWED_PREFIXES)


def _names_truth(text: object) -> bool:
    """'truth' or a dotted path through it ('truth.hand_position', 'world.truth')."""
    return isinstance(text, str) and TRUTH in text.split(".")


def _callee_name(func: ast.expr) -> str:
    if isinstance(func, ast.Name):
        return func.id
    if isinstance(func, ast.Attribute):
        return func.attr
    return ""


class _Checker(ast.NodeVisitor):
    def __init__(self, where: str, alias_attrs: set[str]) -> None:
        self.where = where
        self.functions: list[str] = []  # enclosing function names, outermost first
        # names bound to the truth object, per function scope (module at [0]); reading one is
        # flagged where it is bound (outside allowed functions), or when an allowed function
        # returns it or hands it on
        self.local_aliases: list[set[str]] = [set()]
        self.alias_attrs = alias_attrs  # attribute names that hold the truth object anywhere
        self.found: list[str] = []
        self.new_alias_attrs: set[str] = set()

    # -- where we are ---------------------------------------------------------------------------
    @property
    def allowed(self) -> bool:
        return any(_allowed_name(name) for name in self.functions)

    def _flag(self, node: ast.AST, what: str) -> None:
        func = self.functions[-1] if self.functions else "<module>"
        self.found.append(f"{self.where}:{node.lineno} in {func}(): {what}")

    def _visit_function(self, node) -> None:
        self.functions.append(node.name)
        self.local_aliases.append(set())
        self.generic_visit(node)
        self.local_aliases.pop()
        self.functions.pop()

    visit_FunctionDef = _visit_function
    visit_AsyncFunctionDef = _visit_function

    # -- what the truth object is ---------------------------------------------------------------
    def is_truth_object(self, node: ast.AST | None) -> bool:
        """The truth object itself (or a bound method of it), not a value read from it."""
        if isinstance(node, ast.Attribute):
            return node.attr == TRUTH or self.is_truth_object(node.value) and not \
                isinstance(node.ctx, ast.Store)
        if isinstance(node, ast.Call):
            return (_callee_name(node.func) == "getattr" and len(node.args) >= 2
                    and isinstance(node.args[1], ast.Constant)
                    and _names_truth(node.args[1].value))
        if isinstance(node, ast.Subscript):
            return (isinstance(node.slice, ast.Constant) and node.slice.value == TRUTH)
        if isinstance(node, ast.Name):
            return any(node.id in scope for scope in self.local_aliases)
        if isinstance(node, (ast.Tuple, ast.List)):
            return any(self.is_truth_object(e) for e in node.elts)
        if isinstance(node, ast.NamedExpr):
            return self.is_truth_object(node.value)
        return False

    # -- reads ----------------------------------------------------------------------------------
    def visit_Attribute(self, node: ast.Attribute) -> None:
        if node.attr == TRUTH and not self.allowed:
            self._flag(node, "reads .truth")
        elif node.attr in self.alias_attrs and not self.allowed \
                and isinstance(node.ctx, ast.Load):
            self._flag(node, f"reads .{node.attr}, which holds world.truth")
        self.generic_visit(node)

    def visit_Subscript(self, node: ast.Subscript) -> None:
        if isinstance(node.slice, ast.Constant) and node.slice.value == TRUTH \
                and not self.allowed:
            self._flag(node, "reads ['truth']")
        self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        callee = _callee_name(node.func)
        if callee in ("getattr", "attrgetter", "__getattribute__") and not self.allowed and any(
                isinstance(a, ast.Constant) and _names_truth(a.value) for a in node.args):
            self._flag(node, f"{callee}(..., 'truth')")
        if self.allowed and callee and not _allowed_name(callee):
            for arg in list(node.args) + [k.value for k in node.keywords]:
                if self.is_truth_object(arg):
                    self._flag(node, f"hands world.truth to {callee}(), which is not a metric "
                               "or trial set-up function")
        self.generic_visit(node)

    def visit_Return(self, node: ast.Return) -> None:
        if self.allowed and self.is_truth_object(node.value):
            self._flag(node, "returns world.truth itself (return what it measures instead)")
        self.generic_visit(node)

    visit_Yield = visit_Return

    # -- aliases --------------------------------------------------------------------------------
    def _bind(self, targets: list[ast.expr], value: ast.AST | None) -> None:
        if not self.is_truth_object(value):
            return
        for target in targets:
            for node in ast.walk(target):
                if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                    self.local_aliases[-1].add(node.id)
                elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
                    self.new_alias_attrs.add(node.attr)

    def visit_Assign(self, node: ast.Assign) -> None:
        self.visit(node.value)  # the value first: `t = t.x` reads before it binds
        self._bind(node.targets, node.value)
        for target in node.targets:
            self.visit(target)

    def visit_AnnAssign(self, node: ast.AnnAssign) -> None:
        if node.value is not None:
            self.visit(node.value)
            self._bind([node.target], node.value)
        self.visit(node.target)

    def visit_NamedExpr(self, node: ast.NamedExpr) -> None:
        self.visit(node.value)
        self._bind([node.target], node.value)

    def visit_withitem(self, node: ast.withitem) -> None:
        self.visit(node.context_expr)
        if node.optional_vars is not None:
            self._bind([node.optional_vars], node.context_expr)
            self.visit(node.optional_vars)


def truth_violations(source: str, where: str = "<source>") -> list[str]:
    """Every place in `source` that reads world.truth outside the allowed functions."""
    tree = ast.parse(source, filename=where)
    alias_attrs: set[str] = set()
    while True:  # attribute aliases made anywhere in the module count everywhere in it
        checker = _Checker(where, alias_attrs)
        checker.visit(tree)
        if checker.new_alias_attrs <= alias_attrs:
            return checker.found
        alias_attrs |= checker.new_alias_attrs


def package_sources(exempt: tuple[str, ...] = EXEMPT_FOLDERS):
    """(path relative to the package, path shown in messages, source) of every module outside
    the exempt folders."""
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] not in exempt:
            yield rel, str(path.relative_to(PACKAGE.parent)), path.read_text()


def package_violations() -> list[str]:
    return [found for _, where, source in package_sources()
            for found in truth_violations(source, where)]


def test_truth_is_read_only_by_metric_and_trial_setup_functions():
    found = package_violations()
    assert not found, ("world.truth is for metrics and trial set-up only: read it inside a "
                       f"function named {', '.join(p + '*' for p in ALLOWED_PREFIXES)}:\n"
                       + "\n".join(found))


def _check(code: str) -> list[str]:
    return truth_violations(textwrap.dedent(code))


def test_allowed_reads_are_not_flagged():
    assert _check("""
        def _measure_error(world):
            t = world.truth
            err = t.hand_position() - world.truth.object_position("ball")
            return float(abs(err).max())

        def score_trials(world):
            hand = getattr(world, "truth").hand_position()
            return [(lambda: world.truth.link_position(n))() for n in "ab"]

        class S:
            def _setup_trial(self, world):
                def inner():
                    return world.truth.object_pose("ball")
                return inner()

            def setup_trial_far(self, world):
                self._measure_errors(world.truth)

            def measure(self, world):
                return world.truth.joint_state()
        """) == []


def test_every_way_round_is_flagged():
    found = _check("""
        import operator

        def run(world):
            a = world.truth.hand_position()                      # 1 plain read
            b = getattr(world, "truth")                          # 2 getattr
            c = operator.attrgetter("truth.hand_position")(world)  # 3 attrgetter
            d = vars(world)["truth"]                             # 4 through the dict
            return a, b, c, d

        class S:
            def _setup_trial(self, world):
                self._oracle = world.truth                       # an alias made where allowed
                peek = world.truth.hand_position
                return peek                                      # 5 returns a bound method

            def control(self):
                return self._oracle.hand_position()              # 6 the alias used elsewhere

            def _score(self, world):
                helper(world.truth)                              # 7 handed to a non-metric

        CACHE = dict(t=None)

        def measure_nothing(world):
            t = world.truth
            return t                                             # 8 returns the object

        def later(world):
            t = 1
            return t                                             # not an alias here: not flagged
        """)
    lines = sorted(int(f.split(":")[1].split()[0]) for f in found)
    assert len(found) == 8, "\n".join(found)
    assert lines == [5, 6, 7, 8, 15, 18, 21, 27], found
    assert any("attrgetter" in f for f in found) and any("['truth']" in f for f in found)
    assert any("holds world.truth" in f for f in found)
    assert any("hands world.truth to helper()" in f for f in found)


def test_module_level_and_class_level_reads_are_flagged():
    found = _check("""
        from x import world
        ORACLE = world.truth
        class S:
            default = world.truth.hand_position()
        """)
    assert len(found) == 2 and all("<module>" in f for f in found)


def test_the_check_scans_every_layer_but_the_simulator():
    layers = {p.relative_to(PACKAGE).parts[0] for p in PACKAGE.rglob("*.py")}
    assert {"stages", "perception", "control", "learning", "core"} <= layers
    assert EXEMPT_FOLDERS == ("sim",)

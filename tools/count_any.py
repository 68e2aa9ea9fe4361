"""Count ``Any`` in the signatures (parameter and return annotations) of a package's functions.

    python tools/count_any.py tiangou [tasks flows]

Prints the count per package and the ten files with the most. An annotation counts once per ``Any`` it names
(``dict[str, Any]`` is one, ``Any | None`` is one).
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path


def count_file(path: Path) -> int:
    tree = ast.parse(path.read_text(), filename=str(path))
    n = 0
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            a = node.args
            anns = [x.annotation for x in [*a.posonlyargs, *a.args, *a.kwonlyargs] if x.annotation is not None]
            anns += [x.annotation for x in (a.vararg, a.kwarg) if x is not None and x.annotation is not None]
            if node.returns is not None:
                anns.append(node.returns)
            for ann in anns:
                for sub in ast.walk(ann):
                    if (isinstance(sub, ast.Name) and sub.id == "Any") or (
                            isinstance(sub, ast.Attribute) and sub.attr == "Any"):
                        n += 1
                    elif isinstance(sub, ast.Constant) and isinstance(sub.value, str) and "Any" in sub.value:
                        n += sub.value.count("Any")
    return n


def main(argv: list[str]) -> int:
    for pkg in argv or ["tiangou"]:
        per = Counter({str(p): count_file(p) for p in sorted(Path(pkg).rglob("*.py")) if "lcm_types" not in p.parts})
        print(f"{pkg}: {sum(per.values())} Any in signatures, in {sum(1 for v in per.values() if v)} files")
        for f, c in per.most_common(10):
            if c:
                print(f"  {c:4d}  {f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

"""Write the ```python blocks of Markdown files as modules, for mypy.

    python crates/pneu-py/tools/readme_snippets.py OUTDIR README.md [MORE.md ...]

Every block becomes ``OUTDIR/<file stem>_<n>.py`` with a header that
imports ``pneu`` (a block may use it without importing it: the text around
it did). A block right after a line ``<!-- mypy: skip -->`` is left out
(placeholders, other packages' untyped APIs). A block that is not Python at
all (a signature written out, ``...`` lines) is reported and left out.
Prints one line per file written; exit status 1 if no block was found.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path
from typing import Iterator, List, Tuple

HEADER = "# {source}, lines {first}-{last} (tools/readme_snippets.py)\nimport pneu  # noqa: F401\n\n"
FENCE = re.compile(r"^(\s*)```+\s*(\w+)?")
SKIP = re.compile(r"<!--\s*mypy:\s*skip\b")


def blocks(text: str) -> Iterator[Tuple[int, int, str, bool]]:
    """(first line, last line, code, skipped) of every ```python block."""
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m and (m.group(2) or "").lower() in ("python", "py", "python3"):
            indent = len(m.group(1))
            skipped = i > 0 and bool(SKIP.search(lines[i - 1]))
            j = i + 1
            body: List[str] = []
            while j < len(lines) and not lines[j].strip().startswith("```"):
                body.append(lines[j][indent:] if lines[j][:indent].isspace() else lines[j])
                j += 1
            yield i + 2, j, "\n".join(body) + "\n", skipped
            i = j + 1
        elif m:  # another language: skip to its end
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            i = j + 1
        else:
            i += 1


def main(argv: List[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    written = 0
    for md in argv[1:]:
        path = Path(md)
        stem = re.sub(r"\W+", "_", str(path.with_suffix(""))).strip("_").lower()
        for n, (first, last, code, skipped) in enumerate(blocks(path.read_text()), 1):
            where = f"{md}:{first}-{last}"
            if skipped:
                print(f"skipped {where} (<!-- mypy: skip -->)")
                continue
            try:
                ast.parse(code)
            except SyntaxError as e:
                print(f"skipped {where}: not Python ({e.msg}, line {first - 1 + (e.lineno or 1)})")
                continue
            target = out / f"{stem}_{n}.py"
            target.write_text(HEADER.format(source=md, first=first, last=last) + code)
            print(f"{where} -> {target}")
            written += 1
    if written == 0:
        print("readme_snippets.py: no ```python block found", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

#!/usr/bin/env python3
"""The docs say what holds: docs/architecture.md names every part of the tree
and every path it names exists.

    docs_test.py SOURCE_DIR

Checks, failing with the offending names:
- each path in architecture.md (a word starting with a top-level folder of
  the tree, `{a,b}` alternatives expanded, `*` globs matched) exists;
- each top-level folder of the tree, and each room of the libraries
  (include/legged/*, src/legged/*, sim/include/sim, sim/src), is named there.
"""
import glob
import itertools
import os
import re
import sys

TOP = ["include", "src", "sim", "apps", "examples", "python", "tests", "bench", "tools", "cmake", "scripts", "docs"]


def expand(path):
    """a/{b,c}.hpp -> [a/b.hpp, a/c.hpp]"""
    parts = re.split(r"\{([^}]*)\}", path)
    choices = [[p] if i % 2 == 0 else p.split(",") for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def main():
    src = sys.argv[1]
    text = open(os.path.join(src, "docs", "architecture.md"), encoding="utf-8").read()
    word = re.compile(r"(?<![\w./-])((?:%s)/[\w./{},*-]*)" % "|".join(TOP))
    named = sorted({m.group(1).rstrip(".,:;)") for m in word.finditer(text)})
    missing = []
    for path in named:
        for p in expand(path):
            full = os.path.join(src, p)
            if not (glob.glob(full) if "*" in p else os.path.exists(full)):
                missing.append(p)
    rooms = [t for t in TOP if os.path.isdir(os.path.join(src, t))]
    for parent in ("include/legged", "src/legged"):
        rooms += [parent + "/" + d for d in sorted(os.listdir(os.path.join(src, parent)))
                  if os.path.isdir(os.path.join(src, parent, d))]
    rooms += ["sim/include/sim", "sim/src"]
    unnamed = [r for r in rooms if not any(n == r or n.startswith(r + "/") or n == r + "/" for n in named)
               and not re.search(r"(?<![\w/])%s/" % re.escape(r), text)]
    print("docs_test: %d paths named in docs/architecture.md, %d rooms checked" % (len(named), len(rooms)))
    ok = True
    if missing:
        ok = False
        print("docs_test: docs/architecture.md names paths that do not exist: " + ", ".join(missing))
    if unnamed:
        ok = False
        print("docs_test: docs/architecture.md does not name these parts of the tree: " + ", ".join(unnamed))
    print("docs_test: %s" % ("ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

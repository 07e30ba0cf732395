#!/usr/bin/env python3
"""The docs say what holds: docs/architecture.md names every part of the tree
and every path it names exists; the tree speaks of the project, not of the
sittings it was written in (the word for a sitting, SESSION_WORD, in no
tracked text file).

    docs_test.py SOURCE_DIR

Checks, failing with the offending names:
- each path in architecture.md (a word starting with a top-level folder of
  the tree, `{a,b}` alternatives expanded, `*` globs matched) exists;
- each top-level folder of the tree, and each room of the libraries
  (include/legged/*, src/legged/*, sim/include/sim, sim/src), is named there;
- no tracked text file (git ls-files; without git, every file outside
  build/ and runs/) has SESSION_WORD or its plural.
"""
import glob
import itertools
import os
import re
import subprocess
import sys

SESSION_WORD = "sess" + "ion"  # spelt apart, so that this file passes its own check
TOP = ["include", "src", "sim", "apps", "examples", "python", "tests", "bench", "tools", "cmake", "scripts", "docs"]


def expand(path):
    """a/{b,c}.hpp -> [a/b.hpp, a/c.hpp]"""
    parts = re.split(r"\{([^}]*)\}", path)
    choices = [[p] if i % 2 == 0 else p.split(",") for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def tracked_files(src):
    try:
        out = subprocess.run(["git", "-C", src, "ls-files", "-z"], capture_output=True, check=True).stdout
        return [f for f in out.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for root, dirs, names in os.walk(src):
            dirs[:] = [d for d in dirs if d not in (".git", "build", "runs")]
            files += [os.path.relpath(os.path.join(root, n), src) for n in names]
        return files


def files_naming_sessions(src):
    word = re.compile(rb"\b" + SESSION_WORD.encode() + rb"s?\b", re.IGNORECASE)
    hits = []
    for f in tracked_files(src):
        path = os.path.join(src, f)
        try:
            data = open(path, "rb").read()
        except OSError:
            continue
        if b"\0" in data[:4096]:
            continue  # binary (images)
        for n, line in enumerate(data.splitlines(), 1):
            if word.search(line):
                hits.append("%s:%d" % (f, n))
    return hits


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
    sittings = files_naming_sessions(src)
    if sittings:
        ok = False
        print("docs_test: the word '%s' in: " % SESSION_WORD + ", ".join(sittings[:20]) +
              (" and %d more" % (len(sittings) - 20) if len(sittings) > 20 else ""))
    print("docs_test: %s" % ("ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

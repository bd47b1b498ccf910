"""The project's documents point only inside the project: every reference of the form
`PATH.md, "Section"` (from the root, docs/ or the citing file's folder) in a tracked file names a file of the
repository and a heading or a bold list title (`- **Section**`) of it; and no document, example,
source or script cites a folder outside the checkout or an issue of the tracker, which a user's
checkout does not have.

usage: check_references.py SOURCE_DIR
"""
import os
import re
import subprocess
import sys

REFERENCE = re.compile(r"((?:[A-Za-z0-9_-]+/)*[A-Za-z0-9_-]+\.md)\)?`?,\s*\"([^\"\n]+)\"")
OUTSIDE = re.compile(r"\.\./shared|shared/(?:seed|design)|\b[Ii]ssue #?\d+")


def anchors(path):
    names = []
    for line in open(path, encoding="utf-8"):
        if line.startswith("#"):
            names.append(line.lstrip("#").strip())
        bold = re.match(r"\s*- \*\*([^*]+)\*\*", line)
        if bold:
            names.append(bold.group(1).strip())
    return names


def main():
    root = sys.argv[1]
    tracked = subprocess.run(["git", "-C", root, "ls-files"], capture_output=True, text=True, check=True).stdout.split()
    problems = []
    for name in tracked:
        path = os.path.join(root, name)
        if not os.path.isfile(path) or name.startswith("tests/docs/check_references"):
            continue
        try:
            text = open(path, encoding="utf-8").read()
        except UnicodeDecodeError:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            if OUTSIDE.search(line):
                problems.append(f"{name}:{number}: points outside the project: {line.strip()}")
        for match in REFERENCE.finditer(text):
            doc, section = match.groups()
            candidates = [os.path.join(root, doc), os.path.join(root, "docs", doc), os.path.join(os.path.dirname(path), doc)]
            target = next((c for c in candidates if os.path.isfile(c)), None)
            line = text.count("\n", 0, match.start()) + 1
            if target is None:
                problems.append(f"{name}:{line}: {doc}: no such document")
            elif not any(section in anchor for anchor in anchors(target)):
                problems.append(f"{name}:{line}: {doc} has no section \"{section}\"")
    for p in problems:
        print(p)
    if problems:
        sys.exit(1)
    print(f"{len(tracked)} files: every reference resolves inside the project")


main()

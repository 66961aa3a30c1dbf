#!/usr/bin/env python3
"""The layers of src/ depend one way (ARCHITECTURE.md): mps <- case <- run <- study <- apps.

A file may include a project header only by its layer-qualified path ("mps/solver.hpp"), and
only from its own layer or one below; src/mps/ includes nothing of the project outside itself,
not even the generated version.hpp, and none of the libraries that read or write files.
Usage: check-layers.py [ROOT]   (default: the repository this script is in). Exit 1 on any
violation, each printed as FILE:LINE: what is wrong.
"""
import os
import re
import sys

LAYERS = ["mps", "case", "run", "study"]  # lowest first
APPS = "apps"
GENERATED = {"version.hpp"}  # written into the build folder by cmake/version.cmake
# What the physics may not use: file formats and streams belong to the case and run layers.
MPS_FORBIDDEN = re.compile(
    r"<(toml\+\+/.*|nlohmann/.*|CLI/.*|fmt/.*|fstream|iostream|iosfwd|istream|ostream|sstream|"
    r"cstdio|stdio\.h|filesystem)>")
QUOTED = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
ANGLED = re.compile(r"^\s*#\s*include\s*<([^>]+)>")
SOURCES = (".cpp", ".hpp", ".cc", ".h", ".hh", ".inl", ".ipp", ".tpp")


def rank(layer):
    return len(LAYERS) if layer == APPS else LAYERS.index(layer)


def check_file(path, layer, problems):
    with open(path, encoding="utf-8") as f:
        lines = f.readlines()
    for number, text in enumerate(lines, 1):
        where = f"{path}:{number}"
        quoted, angled = QUOTED.match(text), ANGLED.match(text)
        target = quoted.group(1) if quoted else angled.group(1) if angled else None
        if target is None:
            continue
        head = target.split("/", 1)[0]
        project = quoted is not None or head in LAYERS or target in GENERATED
        if not project:  # a library or system header
            if layer == "mps" and MPS_FORBIDDEN.match(f"<{target}>"):
                problems.append(f"{where}: src/mps/ includes <{target}>: file formats and "
                                "streams belong to the case and run layers")
            continue
        if target in GENERATED:
            if layer == "mps":
                problems.append(f"{where}: src/mps/ includes {target}: the physics knows "
                                "nothing of the build or the run")
            continue
        parts = target.split("/")
        if "/" not in target or head not in LAYERS or ".." in parts or "." in parts:
            problems.append(f'{where}: "{target}" is not a layer-qualified path '
                            f'(one of {", ".join(LAYERS)}/..., without . or ..)')
            continue
        if rank(head) > rank(layer):
            problems.append(f"{where}: {layer} includes {target} of the higher layer {head} "
                            f"(the order is {' <- '.join(LAYERS)} <- apps)")


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    problems, count = [], 0
    src = os.path.join(root, "src")
    for entry in sorted(os.listdir(src)):
        full = os.path.join(src, entry)
        if os.path.isdir(full) and entry not in LAYERS:
            problems.append(f"{full}: a folder that is no layer ({', '.join(LAYERS)})")
        elif os.path.isfile(full) and entry.endswith(SOURCES):
            problems.append(f"{full}: a source outside the layers' folders")
    for layer in LAYERS + [APPS]:
        base = os.path.join(root, "src", layer) if layer != APPS else os.path.join(root, APPS)
        for dirpath, _, names in os.walk(base):
            for name in sorted(names):
                if name.endswith(SOURCES):
                    check_file(os.path.join(dirpath, name), layer, problems)
                    count += 1
    for p in problems:
        print(p)
    if problems:
        print(f"layers: {len(problems)} violation(s) in {count} files")
        return 1
    print(f"layers: {count} files, every include one way ({' <- '.join(LAYERS)} <- apps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

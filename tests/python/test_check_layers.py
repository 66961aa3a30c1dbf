#!/usr/bin/env python3
"""scripts/check-layers.py on small trees made here: a clean one passes, and each kind of
violation (an upward include, an unqualified one, the physics reading a file format or the
build's version, a source outside the layers) fails naming its FILE:LINE."""
import os
import subprocess
import sys
import shutil
import tempfile

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                      "check-layers.py")


def tree(files):
    root = tempfile.mkdtemp(prefix="layers-")
    for path, text in files.items():
        full = os.path.join(root, path)
        os.makedirs(os.path.dirname(full), exist_ok=True)
        with open(full, "w") as f:
            f.write(text)
    return root


def run(root):
    r = subprocess.run([sys.executable, SCRIPT, root], stdout=subprocess.PIPE, text=True)
    return r.returncode, r.stdout


CLEAN = {
    "src/mps/solver.hpp": "#pragma once\n#include <vector>\n#include \"mps/kernel.hpp\"\n",
    "src/mps/kernel.hpp": "#pragma once\n",
    "src/case/loader.cpp": "#include <toml++/toml.hpp>\n#include \"mps/solver.hpp\"\n",
    "src/run/run.cpp": "#include \"case/loader.cpp\"\n#include \"version.hpp\"\n",
    "src/study/study.cpp": "#include \"run/run.cpp\"\n",
    "apps/main.cpp": "#include \"study/study.cpp\"\n",
}

BAD = [
    ("src/mps/kernel.hpp", "#pragma once\n#include \"case/loader.cpp\"\n",
     "src/mps/kernel.hpp:2: mps includes case/loader.cpp of the higher layer case"),
    ("src/case/loader.cpp", "#include \"run/run.cpp\"\n",
     "src/case/loader.cpp:1: case includes run/run.cpp of the higher layer run"),
    ("src/run/run.cpp", "\n#include \"loader.cpp\"\n",
     "src/run/run.cpp:2: \"loader.cpp\" is not a layer-qualified path"),
    ("src/mps/kernel.hpp", "#include <fstream>\n",
     "src/mps/kernel.hpp:1: src/mps/ includes <fstream>"),
    ("src/mps/kernel.hpp", "#include \"version.hpp\"\n",
     "src/mps/kernel.hpp:1: src/mps/ includes version.hpp"),
    ("src/stray.cpp", "\n", "src/stray.cpp: a source outside the layers' folders"),
    ("src/mps/kernel.hpp", "#include <case/loader.cpp>\n",
     "src/mps/kernel.hpp:1: mps includes case/loader.cpp of the higher layer case"),
    ("src/mps/kernel.hpp", "#include \"mps/../run/run.cpp\"\n",
     "src/mps/kernel.hpp:1: \"mps/../run/run.cpp\" is not a layer-qualified path"),
    ("src/mps/inline.inl", "#include \"case/loader.cpp\"\n",
     "src/mps/inline.inl:1: mps includes case/loader.cpp of the higher layer case"),
    ("src/mps/kernel.hpp", "#include <sstream>\n",
     "src/mps/kernel.hpp:1: src/mps/ includes <sstream>"),
]


def main():
    failures = 0
    roots = [tree(CLEAN)]
    rc, out = run(roots[0])
    if rc != 0:
        print(f"FAIL: the clean tree was refused:\n{out}")
        failures += 1
    for path, text, expected in BAD:
        files = dict(CLEAN)
        files[path] = text
        root = tree(files)
        roots.append(root)
        rc, out = run(root)
        if rc != 1 or expected not in out.replace(root + "/", ""):
            print(f"FAIL: {path} with {text!r}: exit {rc}, expected {expected!r} in:\n{out}")
            failures += 1
    for root in roots:
        shutil.rmtree(root, ignore_errors=True)
    print(f"{1 + len(BAD) - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

"""What the reliability scripts share: a fresh work folder and a list of named checks."""
import os
import shutil


def fresh(folder):
    """Empties folder (or makes it) and returns it."""
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    return folder


class Checks:
    """expect(ok, what) prints each check as it is made; exit_code() lists the failed ones."""

    def __init__(self):
        self.failures = []

    def expect(self, ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            self.failures.append(what)
        return ok

    def exit_code(self):
        for what in self.failures:
            print("FAIL", what)
        print(f"{len(self.failures)} failure(s)")
        return 1 if self.failures else 0

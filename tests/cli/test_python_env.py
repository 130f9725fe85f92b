"""The Python scripts run with the interpreter the docs name (/usr/bin/python3), or stop with
one line naming the missing module and the setup command (issue 15): never a traceback because
another python3 is first on PATH."""

import os
import shutil
import subprocess
import tempfile
import unittest

from hopstab_cli import SOURCE_DIR

SCRIPTS = ["figures.py", "h5compare.py", "report.py", "reproduce.py"]


def script(name):
    return os.path.join(SOURCE_DIR, "scripts", name)


class PythonEnvTest(unittest.TestCase):
    def test_documented_interpreter_without_modules_says_so_in_one_line(self):
        # -S drops site-packages: Debian's own python3 then has no h5py, as a bare python
        # would; there is no other interpreter to fall back to.
        for name in SCRIPTS:
            with self.subTest(script=name):
                p = subprocess.run(["/usr/bin/python3", "-S", script(name), "--help"],
                                   capture_output=True, text=True, timeout=60, cwd=SOURCE_DIR)
                self.assertEqual(p.returncode, 2, p.stderr)
                lines = p.stderr.strip().splitlines()
                self.assertEqual(len(lines), 1, p.stderr)
                self.assertNotIn("Traceback", p.stderr)
                self.assertIn("h5py", lines[0])
                self.assertIn("bash scripts/setup.sh", lines[0])
                self.assertIn(name, lines[0])

    def test_other_interpreter_first_on_path_reruns_under_the_documented_one(self):
        # A different interpreter binary without the modules (a copy of Debian's, run with
        # -S, stands in for pyenv / conda): the script re-runs itself under /usr/bin/python3.
        with tempfile.TemporaryDirectory() as tmp:
            other = os.path.join(tmp, "python3")
            shutil.copy(os.path.realpath("/usr/bin/python3"), other)
            for name in SCRIPTS:
                with self.subTest(script=name):
                    p = subprocess.run([other, "-S", script(name), "--help"],
                                       capture_output=True, text=True, timeout=60,
                                       cwd=SOURCE_DIR)
                    self.assertEqual(p.returncode, 0, p.stderr)
                    self.assertIn("usage", p.stdout.lower())
                    self.assertNotIn("Traceback", p.stderr)


if __name__ == "__main__":
    unittest.main()

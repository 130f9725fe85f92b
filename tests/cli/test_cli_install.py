"""Issue 15: `hopstab` on PATH after setup without root: `cmake --install BUILD --prefix P`
puts a working P/bin/hopstab (and the scripts `hopstab report` needs under P/share)."""

import os
import subprocess
import unittest

from hopstab_cli import BINARY, TempDirTest, binary_available

BUILD_DIR = os.path.dirname(os.path.dirname(BINARY))  # <build>/apps/hopstab


@unittest.skipUnless(binary_available() and
                     os.path.exists(os.path.join(BUILD_DIR, "CMakeCache.txt")),
                     "hopstab build tree not found")
class Install(TempDirTest):
    def test_user_prefix_install_gives_a_working_hopstab(self):
        prefix = self.path("prefix")
        r = subprocess.run(["cmake", "--install", BUILD_DIR, "--prefix", prefix],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        exe = os.path.join(prefix, "bin", "hopstab")
        self.assertTrue(os.access(exe, os.X_OK))
        v = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=30)
        self.assertEqual(v.returncode, 0, v.stderr)
        self.assertTrue(v.stdout.startswith("hopstab "))
        self.assertTrue(os.path.isfile(os.path.join(prefix, "share", "hopstab", "scripts",
                                                    "h5compare.py")))
        # On PATH, it is found by name.
        env = dict(os.environ, PATH=os.path.join(prefix, "bin") + os.pathsep + os.environ["PATH"])
        w = subprocess.run(["hopstab", "help"], capture_output=True, text=True, env=env,
                           timeout=30)
        self.assertEqual(w.returncode, 0, w.stderr)


if __name__ == "__main__":
    unittest.main()

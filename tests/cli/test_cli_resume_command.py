"""Issue 15, "Long runs": the printed resume command is shell-quoted and complete. Today's
bug: `--set grid.model.gamma=linspace(10,40,300)` came back unquoted (a bash syntax error when
pasted) and `--threads 1` was dropped. The expected command is the one the user typed, minus
nothing: bash must parse it into the same words."""

import os
import signal
import subprocess
import time
import unittest

from hopstab_cli import SLIP_CONFIG, TempDirTest, binary_available, popen, write


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ResumeCommand(TempDirTest):
    def test_resume_command_pastes_into_bash_with_every_option(self):
        job = write(self.path("r.ini"), "[job]\nname = rq\nanalysis = stability\n[model]\n"
                    "include = " + SLIP_CONFIG + "\n[grid]\nmodel.theta_td = linspace(100, 125,"
                    " 200) deg\n[analysis]\ny = 1.2\nxdot = 3\n")
        out = self.path("out dir", "r q.h5")
        os.mkdir(self.path("out dir"))
        setting = "grid.model.gamma=linspace(10,40,300)"
        p = popen(["run", job, "--set", setting, "--threads", "1", "-o", out, "-q"],
                  cwd=self.dir)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and p.poll() is None and \
                not os.path.exists(out + ".journal"):
            time.sleep(0.1)
        time.sleep(0.5)
        self.assertIsNone(p.poll(), "the run ended before it could be stopped")
        p.send_signal(signal.SIGINT)
        _, stderr = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 130, stderr)
        line = next(l for l in stderr.splitlines() if "Resume with: " in l)
        cmd = line.split("Resume with: ", 1)[1]
        # bash parses it (no syntax error) into exactly the words a user means.
        words = subprocess.run(["bash", "-c", 'printf "%s\\n" ' + cmd], capture_output=True,
                               text=True, timeout=10)
        self.assertEqual(words.returncode, 0, words.stderr + cmd)
        self.assertEqual(words.stdout.splitlines(),
                         ["hopstab", "run", job, "--set", setting, "--output", out, "--threads",
                          "1"])


if __name__ == "__main__":
    unittest.main()

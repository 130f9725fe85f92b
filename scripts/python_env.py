"""Make hopstab's Python scripts run with an interpreter that has their modules.

The docs name Debian's /usr/bin/python3, which scripts/setup.sh gives h5py, numpy and
matplotlib. A user whose PATH puts another python3 first (pyenv, conda, a venv) would get a
traceback from `python3 scripts/X.py`; instead the script re-runs itself under /usr/bin/python3
when that interpreter is a different one, and otherwise stops with one line naming the missing
modules and the setup command (exit 2, the scripts' usage/missing exit code).
"""
import importlib.util
import os
import sys

DOCUMENTED = "/usr/bin/python3"
_REEXEC_MARK = "HOPSTAB_PYTHON_REEXEC"


def require(*modules):
    """Return when every module in `modules` can be imported; else re-exec or exit 2."""
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if not missing:
        return
    script = os.path.relpath(os.path.abspath(sys.argv[0]))
    here = os.path.realpath(sys.executable or "")
    if (os.access(DOCUMENTED, os.X_OK) and os.path.realpath(DOCUMENTED) != here
            and not os.environ.get(_REEXEC_MARK)):
        # The marker stops a loop when the documented interpreter lacks them too.
        os.environ[_REEXEC_MARK] = "1"
        sys.stdout.flush()
        sys.stderr.flush()
        os.execv(DOCUMENTED, [DOCUMENTED, os.path.abspath(sys.argv[0])] + sys.argv[1:])
    sys.stderr.write(
        f"{script}: Python module{'s' if len(missing) > 1 else ''} {', '.join(missing)} not "
        f"installed for {sys.executable or 'this interpreter'}; run `bash scripts/setup.sh` "
        f"and then `{DOCUMENTED} {script}`\n")
    sys.exit(2)

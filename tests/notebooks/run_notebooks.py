"""Execute every notebook in a directory with nbclient (cwd: that directory).

Usage: run_notebooks.py NOTEBOOK_DIR

The notebooks read IMURIG_SESSION_DIR (set by run.sh). Each notebook is one check; a cell
that raises fails it, with the cell's error printed. Executed copies are not written back.
Prints 'N passed, M failed' and exits non-zero when anything failed.
"""

import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    nb_dir = Path(sys.argv[1]).resolve()
    notebooks = sorted(nb_dir.glob("*.ipynb"))
    passed, failed = 0, 0
    if not notebooks:
        print(f"FAIL: no notebooks in {nb_dir}", file=sys.stderr)
        failed += 1
    for path in notebooks:
        nb = nbformat.read(path, as_version=4)
        client = NotebookClient(
            nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(nb_dir)}}
        )
        start = time.monotonic()
        try:
            client.execute()
        except CellExecutionError as e:
            failed += 1
            print(f"FAIL: {path.name}: {e}", file=sys.stderr)
            continue
        passed += 1
        print(f"ok: {path.name} ({time.monotonic() - start:.1f} s)")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""Execute examples/paper.ipynb (nbclient) in its quick mode: CI's notebook check."""
import os
import sys

import nbformat
from nbclient import NotebookClient

path = sys.argv[1] if len(sys.argv) > 1 else "examples/paper.ipynb"
os.environ.setdefault("NADIR_NOTEBOOK_QUICK", "1")
nb = nbformat.read(path, as_version=4)
NotebookClient(nb, timeout=900, kernel_name="python3").execute()
errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
if errors:
    sys.exit(f"{path}: {len(errors)} cells raised")
print(f"{path}: {len(nb.cells)} cells executed")

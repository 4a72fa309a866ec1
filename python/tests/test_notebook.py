"""examples/monte_carlo.ipynb (issue 28): kept without outputs in git, and
executed top to bottom by a real Jupyter kernel (nbclient + ipykernel from
PyPI) against the installed package."""
import json
import os

import nbclient
import nbformat

from conftest import REPO

NOTEBOOK = os.path.join(REPO, "examples", "monte_carlo.ipynb")


def test_notebook_is_stored_without_outputs():
    with open(NOTEBOOK) as f:
        nb = json.load(f)
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code
    for c in code:
        assert c["outputs"] == [], f"cell {c.get('id')}: strip its outputs before committing"
        assert c["execution_count"] is None, f"cell {c.get('id')}: execution count kept"


def test_notebook_executes_top_to_bottom(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError on any failing cell
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    # The study ran where the notebook runs, and its pictures were drawn.
    assert (tmp_path / "out" / "notebook-detection" / "manifest.json").is_file()
    assert any("image/png" in o.get("data", {}) for o in outputs)

"""Docstring and README examples run; the stubs match the runtime (mypy.stubtest) and type
check a client in strict mode."""

from __future__ import annotations

import doctest
import re
import subprocess
import sys
from pathlib import Path

import pytest

import vsamesh
import vsamesh._api
from conftest import CRATE, REPO


def test_docstring_examples() -> None:
    result = doctest.testmod(vsamesh._api, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0


def python_blocks(readme: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", readme.read_text(encoding="utf-8"), flags=re.S)


@pytest.mark.parametrize("readme", [CRATE / "README.md", REPO / "README.md"], ids=["crate", "repo"])
def test_readme_examples(readme: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    if not readme.is_file():
        pytest.skip(f"{readme} not in this checkout")
    blocks = python_blocks(readme)
    if readme.parent == CRATE:
        assert blocks, "the crate README shows Python usage"
    monkeypatch.chdir(REPO)  # examples name shipped meshes relative to the repository root
    namespace: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, str(readme), "exec"), namespace)


def test_stubtest(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "vsamesh"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr


CLIENT = '''
import numpy as np
import numpy.typing as npt
import vsamesh

v: npt.NDArray[np.float64] = np.zeros((3, 3))
f = np.array([[0, 1, 2]])
r: vsamesh.Approximation = vsamesh.approximate(v, f, k=1, metric="l2", weights=[1.0])
labels: npt.NDArray[np.int32] = r.labels
normals: npt.NDArray[np.float64] = r.proxies.normals
ap = vsamesh.Approximator(v, f, smooth_normals=True)
ap.seed(1, method="random", seed=3)
e: float = ap.run(2)
m = ap.merge_best()
if m is not None:
    cost: float = m.cost
try:
    ap.split(0)
except vsamesh.VsameshError as err:
    message: str = str(err)
'''


def test_client_type_checks_strictly(tmp_path: Path) -> None:
    client = tmp_path / "client.py"
    client.write_text(CLIENT)
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", str(client)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_version() -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", vsamesh.__version__)
    assert "py.typed" in {p.name for p in Path(vsamesh.__file__).parent.iterdir()}

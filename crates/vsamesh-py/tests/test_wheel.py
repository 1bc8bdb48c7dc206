"""The shipped wheel (scripts/build_wheel.sh) installs into a fresh virtual environment where
no Rust toolchain is on PATH, and the README examples run there."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from conftest import CRATE, REPO


@pytest.fixture(scope="module")
def wheel() -> Path:
    path = os.environ.get("VSAMESH_WHEEL")
    if not path:
        if os.environ.get("CI") == "true":
            pytest.fail("VSAMESH_WHEEL is not set: run crates/vsamesh-py/scripts/test.sh")
        pytest.skip("VSAMESH_WHEEL is not set (scripts/test.sh builds the wheel)")
    return Path(path)


def test_wheel_is_abi3_manylinux_and_carries_licenses(wheel: Path) -> None:
    assert re.fullmatch(r"vsamesh-[\d.]+-cp39-abi3-manylinux_2_28_x86_64\.whl", wheel.name), wheel
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.endswith("LICENSE-MIT") for n in names), names
    assert any(n.endswith("LICENSE-APACHE") for n in names), names
    assert "vsamesh/py.typed" in names
    metadata = next(n for n in names if n.endswith("METADATA"))
    text = zipfile.ZipFile(wheel).read(metadata).decode()
    assert "Classifier: Programming Language :: Rust" in text
    assert "Project-URL: Repository" in text


def test_wheel_installs_without_rust_and_runs_the_readme(wheel: Path, tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    # PATH without any directory holding cargo or rustc
    path = os.pathsep.join(
        d
        for d in os.environ.get("PATH", "").split(os.pathsep)
        if d and not (Path(d) / "cargo").exists() and not (Path(d) / "rustc").exists()
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CARGO", "RUSTUP"))}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{path}"
    assert shutil.which("cargo", path=env["PATH"]) is None
    subprocess.run(
        [str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
         str(wheel), "trimesh"],
        check=True,
        env=env,
    )
    blocks: list[str] = []
    for readme in (CRATE / "README.md", REPO / "README.md"):
        blocks += re.findall(r"```python\n(.*?)```", readme.read_text(encoding="utf-8"), re.S)
    script = tmp_path / "readme.py"
    script.write_text("\n".join(blocks))
    (tmp_path / "data").symlink_to(REPO / "data")
    out = subprocess.run(
        [str(py), str(script)], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
    check = subprocess.run(
        [str(py), "-c", "import vsamesh, sys; print(vsamesh.__file__)"],
        cwd=tmp_path, env=env, capture_output=True, text=True, check=True,
    )
    assert str(venv) in check.stdout

"""flapcli's kernels are cached under the content of every kernel source (flapcli/jit.py).

numba stamps a cached kernel with its own file only; a caller compiled with another file's
kernel inlined would keep running the old callee after that file changed. These tests check
the list the hash is taken over (every module with a kernel, and every flapcli module such a
module imports), that a change to any listed file changes the folder, and that a kernel is
really cached there.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys

from flapcli import jit

PACKAGE = jit.PACKAGE


def _modules_with_kernels() -> list[str]:
    return sorted(
        str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if "@njit" in p.read_text(encoding="utf-8")
    )


def _flapcli_imports(rel: str) -> set[str]:
    """The flapcli files a module imports at its top level (relative imports)."""
    path = PACKAGE / rel
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = path.parent
    found = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = here
            for _ in range(node.level - 1):
                base = base.parent
            target = base.joinpath(*node.module.split(".")) if node.module else base
            for cand in (target.with_suffix(".py"), target / "__init__.py"):
                if cand.exists():
                    found.add(str(cand.relative_to(PACKAGE)))
                    break
    return found


def test_every_kernel_module_and_what_it_imports_is_hashed():
    kernels = _modules_with_kernels()
    assert kernels, "no kernel found: the scan is broken"
    listed = set(jit.KERNEL_SOURCES)
    for rel in kernels:
        assert rel in listed, f"flapcli/{rel} defines kernels but is not in jit.KERNEL_SOURCES"
        source = (PACKAGE / rel).read_text(encoding="utf-8")
        assert "from numba import njit" not in source, f"flapcli/{rel} bypasses flapcli.jit"
        for dep in _flapcli_imports(rel):
            assert dep in listed, f"flapcli/{rel} imports flapcli/{dep}, which is not hashed"


def test_a_change_to_any_listed_file_changes_the_folder(tmp_path):
    root = tmp_path / "flapcli"
    for rel in jit.KERNEL_SOURCES:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(PACKAGE / rel, root / rel)
    base = jit.sources_hash(root)
    assert base == jit.sources_hash(PACKAGE)  # content, not place
    for rel in jit.KERNEL_SOURCES:
        original = (root / rel).read_bytes()
        (root / rel).write_bytes(original + b"\n# edited\n")
        assert jit.sources_hash(root) != base, rel
        (root / rel).write_bytes(original)
    assert jit.sources_hash(root) == base


def test_a_kernel_is_cached_in_the_hashed_folder(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    code = (
        "import numpy as np; from flapcli.aero.wind import gauss_markov; "
        "gauss_markov(np.zeros((4, 3)), 0.5, 1.0, np.zeros((4, 3)))"
    )
    subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)
    folders = [p.name for p in tmp_path.iterdir()]
    assert folders == [f"flapcli-{jit.sources_hash()}"]
    assert any((tmp_path / folders[0]).rglob("*gauss_markov*.nbi"))

"""rsplan.core.compiled.uncached and compile_note: the status line says when numba compiles a kernel
for the first time, and stays quiet once numba's cache holds it."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from rsplan.core import compiled

pytestmark = pytest.mark.skipif(not compiled.available(), reason="numba off: nothing compiles")


def test_a_kernel_is_uncached_until_its_first_call_then_cached(tmp_path):
    (tmp_path / "kern.py").write_text(textwrap.dedent("""
        from rsplan.core.compiled import jit

        @jit
        def twice(x):
            return 2.0 * x
    """))
    script = textwrap.dedent("""
        import sys
        sys.path.insert(0, sys.argv[1])
        import kern
        from rsplan.core import compiled
        print(bool(compiled.uncached(kern.twice)), repr(compiled.compile_note("planar", kern.twice))[:40])
        kern.twice(1.0)
        print(bool(compiled.uncached(kern.twice)), repr(compiled.compile_note("planar", kern.twice)))
    """)
    env_cache = {"NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    import os

    env = dict(os.environ, **env_cache)
    first = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, env=env)
    assert first.returncode == 0, first.stderr
    lines = first.stdout.splitlines()
    assert lines[0].startswith("True 'planning: compiling the planar kernel") and lines[1] == "False ''"
    again = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, env=env)
    assert again.stdout.splitlines()[0] == "False ''"  # a new process reads numba's cache: no note

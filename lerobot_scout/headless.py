"""What a headless run needs before its first stage: MuJoCo able to render, and the venv's CLIs on PATH.

The point clouds come from MuJoCo's depth renderer, which on a machine without a display runs on EGL (Mesa's
software renderer is enough). Without Mesa's EGL libraries every stage fails deep inside a subprocess with an
OpenGL traceback; `prepare_headless_run` turns that into one line naming the Debian packages. It also puts
the running interpreter's `bin/` on PATH, so that `.venv/bin/python examples/main_job.py` finds
`scout-generate`, `lerobot-train` and `lerobot-eval` without an activated venv.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

# The Debian 12 / Ubuntu packages that give MuJoCo a headless EGL context: the GLVND EGL loader, Mesa's EGL
# vendor library, Mesa's (software) DRI drivers, and the GLVND OpenGL library that PyOpenGL loads.
EGL_APT_PACKAGES = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libopengl0")

# Runs in a fresh interpreter: a failed EGL start can leave a process's OpenGL state unusable.
_PROBE = "import mujoco; context = mujoco.GLContext(8, 8); context.make_current(); context.free()"
_PROBE_TIMEOUT_S = 120


def rendering_problem(gl_backend: str | None = None) -> str | None:
    """None if MuJoCo can open an offscreen context with `gl_backend` (default: $MUJOCO_GL, else egl);
    otherwise the last line of the error."""
    backend = gl_backend or os.environ.get("MUJOCO_GL", "egl")
    try:
        result = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                                env={**os.environ, "MUJOCO_GL": backend}, timeout=_PROBE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return f"opening a MuJoCo {backend} context took longer than {_PROBE_TIMEOUT_S} s"
    if result.returncode == 0:
        return None
    lines = [line for line in (result.stderr or result.stdout).splitlines() if line.strip()]
    return lines[-1] if lines else f"the probe exited with status {result.returncode}"


def put_scripts_on_path() -> None:
    """Prepend the running interpreter's `bin/` (a venv's, when run as `.venv/bin/python`) to PATH, so that
    subprocesses find the console scripts installed next to it."""
    scripts = str(Path(sys.executable).parent)  # not resolved: a venv's python is a symlink out of the venv
    path = os.environ.get("PATH", "")
    if scripts not in path.split(os.pathsep):
        os.environ["PATH"] = os.pathsep.join([scripts, path]) if path else scripts


def prepare_headless_run() -> None:
    """Call first in a job that runs MuJoCo stages in subprocesses. Exits with status 2 and one line on stderr
    naming the apt packages when MuJoCo cannot render."""
    put_scripts_on_path()
    backend = os.environ.get("MUJOCO_GL", "egl")
    problem = rendering_problem(backend)
    if problem is not None:
        hint = (f"on Debian 12 / Ubuntu install Mesa's EGL: sudo apt-get install -y {' '.join(EGL_APT_PACKAGES)}"
                if backend == "egl" else "try MUJOCO_GL=egl")
        print(f"error: MuJoCo cannot render with MUJOCO_GL={backend} ({problem}); {hint}", file=sys.stderr)
        raise SystemExit(2)

"""The compiled kernels of dhkin, built at install (``pip install .`` or ``-e .``).

Everything else about the package is in pyproject.toml. The kernels are plain C11 against the
Python and NumPy C APIs (no other library); gcc or clang and the Python headers are all a build
needs on Linux (``apt-get install gcc python3-dev`` on Debian); MSVC takes its own flags.

``DHKIN_PORTABLE=1`` in the environment builds the plain-C path of every platform-specific one
(no instruction-set clones, no CPU affinity; see src/dhkin/_portable.h), as the wheels of other
platforms than x86-64 Linux are built.
"""

from __future__ import annotations

import os

import numpy as np
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# -O3 for the branch arithmetic; -fno-math-errno lets sqrt inline (errno is never read);
# no -ffast-math: the kernels rely on NaN and infinity behaving as IEEE 754 says.
# -ffp-contract=off: no fused multiply-adds (the default of -std=c11, said explicitly), as in the
# Python product the kernels follow.
_FLAGS = ["-O3", "-fno-math-errno", "-std=c11", "-ffp-contract=off", "-Wall", "-Wextra",
          "-Wno-unused-parameter"]  # fmt: skip
# the D-H product: -fno-trapping-math lets the compiler turn the selects of the branch-free sine
# and cosine into SIMD blends (it changes no value: it only allows evaluating both sides)
_DH_FLAGS = ["-fno-trapping-math"]
_MSVC_FLAGS = ["/O2", "/std:c11", "/W3"]  # MSVC: C11, IEEE semantics by default (/fp:precise)
_HEADERS = ["src/dhkin/_cargs.h", "src/dhkin/_dhlink.h", "src/dhkin/_portable.h",
            "src/dhkin/_threads.h", "src/dhkin/ik/_solver.h",
            "src/dhkin/ik/_general.h", "src/dhkin/traj/_jerk.h"]  # fmt: skip


def _portable() -> bool:
    return os.environ.get("DHKIN_PORTABLE", "").strip() not in ("", "0")


class _BuildExt(build_ext):
    """The flags of the compiler in use: gcc/clang's above, MSVC's own (and no libm to link);
    the kernels compiled side by side, one per core, unless ``--parallel`` says otherwise."""

    def finalize_options(self) -> None:
        super().finalize_options()
        if self.parallel is None:
            self.parallel = os.cpu_count() or 1

    def build_extensions(self) -> None:
        msvc = self.compiler.compiler_type == "msvc"
        for ext in self.extensions:
            dh = ext.name == "dhkin._dhnative"
            ext.extra_compile_args = _MSVC_FLAGS if msvc else [*_FLAGS, *(_DH_FLAGS if dh else [])]
            ext.libraries = [] if msvc else ["m"]
        super().build_extensions()


def _extension(name: str, source: str) -> Extension:
    macros = [("NPY_NO_DEPRECATED_API", "NPY_2_0_API_VERSION")]
    if _portable():
        macros.append(("DHKIN_PORTABLE", "1"))
    return Extension(
        name,
        [source],
        include_dirs=[np.get_include()],
        depends=_HEADERS,  # the headers the modules share
        define_macros=macros,
    )


setup(
    cmdclass={"build_ext": _BuildExt},
    ext_modules=[
        _extension("dhkin.ik._native", "src/dhkin/ik/_native.c"),
        _extension("dhkin._dhnative", "src/dhkin/_dhnative.c"),
        _extension("dhkin.traj._native353", "src/dhkin/traj/_native353.c"),
        _extension("dhkin.traj._nativejerk", "src/dhkin/traj/_nativejerk.c"),
        _extension("dhkin.traj._nativechoice", "src/dhkin/traj/_nativechoice.c"),
    ],
)

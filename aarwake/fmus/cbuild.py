"""Compile the native FMU's ``sources/`` into its shared library: with cmake, or one compiler call.

The sources carry their own CMakeLists.txt (fmu_src/native/CMakeLists.txt); :func:`cmake_commands`
are the three commands docs/native_build.md gives a user, and :func:`compiler_line` is the one
compiler call used where cmake is not installed (the same flags in effect: C99, hidden
visibility with the FMI functions exported, threads, libm). The docs' commands are tested
against these (tests/test_native_fmu.py).
"""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..errors import FmuBuildError

__all__ = [
    "compiler_command",
    "compiler_line",
    "cmake_executable",
    "cmake_commands",
    "compile_binary",
    "platform_folder",
    "shared_suffix",
]

#: the flags of the compiler call, as the CMakeLists.txt sets them (-pthread: the shared embedded
#: table's mutex, aarwake_table_cache.c; libc itself on glibc 2.34 and later, macOS and the BSDs)
COMPILER_FLAGS = (
    "-std=c99",
    "-O2",
    "-fPIC",
    "-shared",
    "-fvisibility=hidden",
    "-pthread",
    "-Wall",
    "-Wextra",
    "-Werror=implicit-function-declaration",  # else a library with a symbol missing at load
)


def compiler_command() -> list:
    """The C compiler to use: ``$CC`` (split like a shell would) or ``cc``; FmuBuildError if neither is there."""
    cc = os.environ.get("CC", "").strip()
    command = shlex.split(cc) if cc else ["cc"]
    if shutil.which(command[0]) is None:
        where = f"CC={cc!r}" if cc else "'cc' on PATH"
        raise FmuBuildError(
            f"no C compiler: {where} was not found; install one (e.g. 'apt-get install gcc') or "
            "set CC to a C99 compiler"
        )
    return command


#: FMI 3.0's architecture names (its binaries folders are <architecture>-<system>)
FMI3_ARCHITECTURES = {"x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64"}


def platform_folder(fmi_version: int = 2) -> str:
    """The binaries folder of this machine: FMI 2.0's linux64, darwin64, win64, ...; FMI 3.0's
    x86_64-linux, aarch64-darwin, x86_64-windows, ... (as the CMakeLists.txt names them)."""
    system = {"linux": "linux", "darwin": "darwin", "win32": "win"}.get(sys.platform)
    if system is None:
        raise FmuBuildError(f"no FMI platform name for {sys.platform} ({platform.machine()})")
    if fmi_version == 3:
        architecture = FMI3_ARCHITECTURES.get(platform.machine().lower())
        if architecture is None or sys.maxsize <= 2**32:
            raise FmuBuildError(f"no FMI 3.0 architecture name here ({platform.machine()}, {sys.platform})")
        return f"{architecture}-{'windows' if system == 'win' else system}"
    return system + ("64" if sys.maxsize > 2**32 else "32")


def shared_suffix() -> str:
    """The shared library's suffix here (.so, .dylib, .dll)."""
    return {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")


def compiler_line(sources_dir, output_path, compiler=("cc",), extra_flags=()) -> list:
    """The one compiler call that builds ``output_path`` from every ``.c`` file of ``sources_dir``."""
    sources_dir = Path(sources_dir)
    c_files = sorted(str(p) for p in sources_dir.glob("*.c"))
    return [*compiler, *COMPILER_FLAGS, *extra_flags, f"-I{sources_dir}", "-o", str(output_path), *c_files, "-lm"]


def cmake_executable():
    """cmake's path: on PATH, else beside this Python (a virtual environment's pip-installed cmake); None if neither."""
    found = shutil.which("cmake")
    if found is None:
        beside = Path(sys.executable).parent / ("cmake.exe" if sys.platform == "win32" else "cmake")
        found = str(beside) if beside.is_file() else None
    return found


def cmake_commands(sources_dir, build_dir, install_prefix, options=(), cmake="cmake") -> list:
    """Configure, build and install: the library lands in ``install_prefix/binaries/<platform>/``.

    ``options``: more ``-D`` settings, e.g. ``("-DAARWAKE_TEST_HOOKS=ON",)``."""
    return [
        [cmake, "-S", str(sources_dir), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release", *options],
        [cmake, "--build", str(build_dir), "--config", "Release"],
        [cmake, "--install", str(build_dir), "--config", "Release", "--prefix", str(install_prefix)],
    ]


def _run(command, what):
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        output = (done.stdout + "\n" + done.stderr).strip()
        raise FmuBuildError(f"{what} failed ({' '.join(map(str, command))}):\n{output[-6000:]}")
    return done


def compile_binary(sources_dir, output_path, extra_flags=(), *, cmake=None, options=(), fmi_version=2) -> Path:
    """Build the shared library ``output_path`` from ``sources_dir``.

    cmake: True builds with the sources' CMakeLists.txt (``options``: its ``-D`` settings), False
    with :func:`compiler_line` (``extra_flags``: more compiler flags), None with cmake when it is
    installed. fmi_version: the standard of the glue in ``sources_dir`` (where cmake installs the
    library). FmuBuildError names the command and its output if the build fails."""
    sources_dir, output_path = Path(sources_dir), Path(output_path)
    compiler = compiler_command()  # a missing compiler named in both ways
    cmake_path = cmake_executable() if cmake in (None, True) else None
    if cmake and cmake_path is None:
        raise FmuBuildError("cmake is not installed (pip install cmake, or your system's package); or build without it")
    output_path.parent.mkdir(parents=True, exist_ok=True)
    if cmake_path is None or not (sources_dir / "CMakeLists.txt").is_file():
        _run(compiler_line(sources_dir, output_path, compiler, extra_flags), "compiling the native FMU")
        return output_path
    with tempfile.TemporaryDirectory(prefix="aarwake_cmake_") as work:
        work = Path(work)
        env_options = list(options)
        if os.environ.get("CC"):  # cmake reads CC itself; given here so that a cached choice cannot differ
            env_options.append(f"-DCMAKE_C_COMPILER={compiler[0]}")
        for command in cmake_commands(sources_dir, work / "build", work / "fmu", env_options, cmake_path):
            _run(command, "building the native FMU with cmake")
        built = work / "fmu" / "binaries" / platform_folder(fmi_version)
        libraries = [p for p in built.glob("*" + shared_suffix())] if built.is_dir() else []
        if len(libraries) != 1:
            raise FmuBuildError(f"cmake installed {libraries or 'nothing'} into {built}, not one library")
        shutil.copy2(libraries[0], output_path)
    return output_path

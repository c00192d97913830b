"""Build tamgen's compiled kernels with the package (everything else is in pyproject.toml).

Each kernel module's numba kernels are compiled ahead of time into an extension
module beside it, so that no command compiles on a user's first run
(``tamgen/native_build.py`` says how they are built, ``tamgen/native.py`` how
they are loaded).  A machine that cannot
build them (no C compiler, a numba without ``numba.pycc``) gets a note and a
working package: its kernels are then compiled on first use, once, and cached.

The kernel modules compile in worker processes, one per core: numba compiles one
function at a time in a process.
"""

from __future__ import annotations

import importlib.util
import multiprocessing
import os
import shutil
import sys
import types
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent

# The modules that call tamgen.jit.compile_kernels (a test checks that none is missing).
KERNEL_MODULES = (
    "tamgen.kernels",
    "tamgen.threshold_kernels",
    "tamgen.render.lines.chain_kernels",
    "tamgen.render.lines.silhouette_kernels",
    "tamgen.render.surface.kernels",
)
# Where the packages' sources are (pyproject.toml's package-dir).
PACKAGE_DIRS = {"tamgen": "tamgen", "tamgen.render": "render"}


def _folder(package: str) -> Path:
    """The source folder of ``package``, after PACKAGE_DIRS."""
    for prefix in sorted(PACKAGE_DIRS, key=len, reverse=True):
        if package == prefix or package.startswith(prefix + "."):
            rest = package[len(prefix) + 1:]
            return ROOT / PACKAGE_DIRS[prefix] / Path(*rest.split(".") if rest else ())
    raise KeyError(package)


def _recipe():
    """tamgen.native_build from this tree.  The packages on the way to the kernel modules are
    stand-ins whose ``__init__`` files do not run: a build environment has numpy and
    numba, not the rest of tamgen's dependencies."""
    for module in KERNEL_MODULES:
        parts = module.split(".")
        for i in range(1, len(parts)):
            package = ".".join(parts[:i])
            if package not in sys.modules:
                stub = types.ModuleType(package)
                stub.__path__ = [str(_folder(package))]
                sys.modules[package] = stub
    import tamgen.native_build

    return tamgen.native_build


def _kernel_module(extension: str) -> str:
    """``pkg._mod_native`` -> ``pkg.mod``."""
    package, _, leaf = extension.rpartition(".")
    return f"{package}.{leaf.removeprefix('_').removesuffix('_native')}"


def _note(text: str) -> None:
    print(f"note: tamgen: {text}", file=sys.stderr)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300] or type(exc).__name__


class BuildKernels(build_ext):
    """Compile the kernels; what fails to build is left to compile on first use."""

    def build_extensions(self) -> None:
        if os.environ.get("TAMGEN_BUILD_KERNELS") == "0":
            # Another step builds them: the Makefile, while pip installs the dependencies.
            self._keep_built(set())
            return
        try:
            recipe = _recipe()
            todo = [ext for ext in self.extensions if not self._up_to_date(recipe, ext)]
        except Exception as exc:
            _note(f"could not prepare the kernels' build ({_one_line(exc)})")
            self._fallback(len(self.extensions), len(self.extensions))
            self._keep_built(set())
            return
        if not todo:
            return
        missing = self._compilers_missing()
        if missing:
            _note(f"no working {missing} compiler ({self.compiler.compiler_so[0]})")
            self._fallback(len(todo), len(todo))
            self._keep_built(set())
            return
        built = self._compile_and_link(recipe, todo)
        self._fallback(len(todo) - len(built), len(todo))
        self._keep_built(built)

    def _keep_built(self, built: set[str]) -> None:
        """Forget what was not built: setuptools would copy it into the tree or the wheel."""
        self.extensions = [ext for ext in self.extensions
                           if ext.name in built or Path(self.get_ext_fullpath(ext.name)).is_file()]

    def _link(self, ext: Extension, objects: list[str], link: dict) -> None:
        """Compile the extension's C runtime and link it with its kernels' object file."""
        for key, value in link.items():
            setattr(ext, key, value)
        ext.extra_objects = objects
        ext.depends = [*ext.depends, *objects]  # else distutils thinks it up to date
        self.build_extension(ext)

    def _compile_and_link(self, recipe, todo: list[Extension]) -> set[str]:
        """Build ``todo``; the names of the extensions built.

        The kernels' LLVM work runs in worker processes, a kernel module each, where the
        platform forks.  Each extension is linked on a thread as soon as its object file
        is ready, while the other modules still compile: the C runtime's compiles and the
        link are compiler processes, about 2 s an extension, which one after another
        added 10 s to an install.  setuptools' own parallel build links on threads too.
        """
        names = {ext.name: _kernel_module(ext.name) for ext in todo}
        for module in names.values():
            recipe.kernel_spec(module)  # read before forking, so each worker has them
        temp = {name: os.path.join(self.build_temp, name) for name in names}
        workers = min(len(todo), os.cpu_count() or 1)
        built: set[str] = set()

        def link(ext: Extension, compiled) -> None:
            try:
                self._link(ext, *compiled)
            except Exception as exc:
                _note(f"could not build {ext.name} ({_one_line(exc)})")
            else:
                built.add(ext.name)

        if workers > 1 and "fork" in multiprocessing.get_all_start_methods():
            pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"))
            with pool, ThreadPoolExecutor(workers) as linkers:
                jobs = {pool.submit(recipe.compile_objects, names[ext.name], temp[ext.name]): ext
                        for ext in todo}
                links = []
                for job in as_completed(jobs):
                    ext = jobs[job]
                    try:
                        compiled = job.result()
                    except Exception as exc:
                        _note(f"could not compile {ext.name} ({_one_line(exc)})")
                        continue
                    links.append(linkers.submit(link, ext, compiled))
                for job in links:
                    job.result()
            return built
        for ext in todo:
            try:
                compiled = recipe.compile_objects(names[ext.name], temp[ext.name])
            except Exception as exc:
                _note(f"could not compile {ext.name} ({_one_line(exc)})")
                continue
            link(ext, compiled)
        return built

    def _compilers_missing(self) -> str | None:
        """"C" or "C++" if that compiler cannot build a trivial file (the extensions' C
        runtime has both), else None: checked before the minutes of LLVM work."""
        temp = Path(self.build_temp) / "compiler-check"
        temp.mkdir(parents=True, exist_ok=True)
        for language, name, text in (("C", "check.c", "int tamgen_check(void) { return 0; }\n"),
                                     ("C++", "check.cpp", "extern \"C\" int tamgen_check() "
                                                          "{ return 0; }\n")):
            source = temp / name
            source.write_text(text)
            try:
                self.compiler.compile([str(source)], output_dir=str(temp))
            except Exception:
                return language
        return None

    def _fallback(self, missing: int, total: int) -> None:
        if missing:
            _note(f"{missing} of {total} kernel modules were not built ahead of time; tamgen "
                  "compiles them with numba on first use instead (seconds per command, once, "
                  "then cached). To build them, install a C and C++ compiler (gcc, g++) and "
                  "reinstall tamgen.")

    def _up_to_date(self, recipe, ext: Extension) -> bool:
        """Whether ``ext`` already holds this tree's kernels; one built in place is copied.

        A wheel built from a tree whose in-place extensions (``pip install -e``) are
        current reuses them instead of compiling the same code again.
        """
        target = Path(self.get_ext_fullpath(ext.name))
        inplace = _folder(ext.name.rpartition(".")[0]) / target.name
        key = recipe.source_key(recipe.kernel_spec(_kernel_module(ext.name)).sources)
        for candidate in dict.fromkeys((target, inplace)):
            if candidate.is_file() and _built_from(ext.name, candidate) == key:
                if candidate != target:
                    target.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(candidate, target)
                return True
        return False


def _built_from(extension: str, path: Path) -> int | None:
    """The source key an extension file records (None if it cannot be loaded here)."""
    try:
        spec = importlib.util.spec_from_file_location(extension, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module.source_key()
    except Exception:
        return None


setup(ext_modules=[Extension(f"{module.rpartition('.')[0]}._{module.rpartition('.')[2]}_native",
                             sources=[]) for module in KERNEL_MODULES],
      cmdclass={"build_ext": BuildKernels})

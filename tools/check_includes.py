#!/usr/bin/env python3
"""The include rules of the library layers (docs/layout.md), checked on every #include.

Usage: /usr/bin/python3 tools/check_includes.py [ROOT]   (ROOT: the source tree, default: this
script's parent's parent). Scans ROOT/include/psmc, ROOT/src and ROOT/apps. Exit 0 when every
include follows the rules, 1 with one line "FILE:LINE: RULE" per violation otherwise.

Layers, by the file's path (a header and its sources belong to the same target):
  core  include/psmc/{model,math,dynamics,control}/, include/psmc/errors.hpp, src/{model,math,dynamics,control}/
  io    include/psmc/io/, src/io/
  sim   include/psmc/sim/, src/sim/
  apps  apps/ (the CLI: may include anything)
Rules:
  core may include core, Eigen and the C++ standard library only (no third-party or POSIX header:
    mujoco, yaml-cpp, urdf, tinyxml, boost, CLI, ...);
  model/ (the robot Model, pure data) may include of psmc only model/ and errors.hpp: the checks
    that need the dynamics live in dynamics/model_check.hpp;
  io may include core and io; sim may include core, io and sim;
  a public header (include/psmc/) of io or sim may include, besides psmc, the standard library,
    Eigen and yaml-cpp only: urdfdom, tinyxml, MuJoCo and Boost are PRIVATE dependencies;
  no library file (core, io, sim) may include CLI11 or a header of apps/.
"""
import pathlib
import re
import sys

INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')

# The C++20 standard library headers (and the C ones in their <cname> form).
STD_HEADERS = set("""
algorithm any array atomic barrier bit bitset cassert cctype cerrno cfenv cfloat charconv chrono
cinttypes climits clocale cmath codecvt compare complex concepts condition_variable coroutine csetjmp
csignal cstdarg cstddef cstdint cstdio cstdlib cstring ctime cuchar cwchar cwctype deque exception
execution expected filesystem format forward_list fstream functional future initializer_list iomanip
ios iosfwd iostream istream iterator latch limits list locale map memory memory_resource mutex new
numbers numeric optional ostream queue random ranges ratio regex scoped_allocator semaphore set
shared_mutex source_location span sstream stack stdexcept stop_token streambuf string string_view
syncstream system_error thread tuple type_traits typeindex typeinfo unordered_map unordered_set
utility valarray variant vector version
""".split())

CORE_DIRS = ("model", "math", "dynamics", "control")
# the layers above core, each a directory pair include/psmc/<dir>/ + src/<dir>/, in order
UPPER_DIRS = ("io", "sim", "analysis", "experiments", "render")
ALLOWED = {"core": {"core"}, "io": {"core", "io"}, "sim": {"core", "io", "sim"},
           "analysis": {"core", "io", "sim", "analysis"}, "experiments": {"core", "io", "sim", "analysis", "experiments"},
           "render": {"core", "io", "sim", "analysis", "experiments", "render"}}
# the library target a layer's sources are built into (for the PRIVATE-dependency message)
TARGET = {"io": "psmc_io", "sim": "psmc_sim", "analysis": "psmc_sim", "experiments": "psmc_sim", "render": "psmc_render"}


def layer_of_file(rel):
    """The layer of a file at rel (a path relative to ROOT), or None when it is not checked."""
    parts = rel.parts
    if parts[:2] == ("include", "psmc") and len(parts) >= 3:
        if parts[2] in ("errors.hpp", "fwd.hpp") or parts[2] in CORE_DIRS:
            return "core"
        if parts[2] in UPPER_DIRS:
            return parts[2]
        return None
    if parts[0] == "src" and len(parts) >= 2:
        if parts[1] in CORE_DIRS:
            return "core"
        if parts[1] in UPPER_DIRS:
            return parts[1]
        return None
    if parts[0] == "apps":
        return "apps"
    return None


def layer_of_include(name):
    """The layer of an included psmc header "psmc/...", or None for any other header."""
    parts = name.split("/")
    if parts[0] != "psmc" or len(parts) < 2:
        return None
    if parts[1] in ("errors.hpp", "fwd.hpp") or parts[1] in CORE_DIRS:
        return "core"
    if parts[1] in UPPER_DIRS:
        return parts[1]
    return "unknown"


def is_model_file(rel):
    """True for a file of model/ (include/psmc/model/, src/model/)."""
    parts = rel.parts
    return parts[:3] == ("include", "psmc", "model") or parts[:2] == ("src", "model")


def model_may_include(name):
    """True for the psmc headers a file of model/ may include: model/ and errors.hpp."""
    parts = name.split("/")
    return parts[1] in ("errors.hpp", "fwd.hpp", "model")


def is_eigen(name):
    return name.startswith("Eigen/") or name.startswith("unsupported/Eigen/")


def is_yaml(name):
    return name.startswith("yaml-cpp/")


def check_file(root, path):
    rel = path.relative_to(root)
    layer = layer_of_file(rel)
    if layer is None or layer == "apps":
        return []
    public = rel.parts[0] == "include"
    out = []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            m = INCLUDE_RE.match(line)
            if not m:
                continue
            name = m.group(2)
            where = f"{rel}:{lineno}"
            inc_layer = layer_of_include(name)
            if inc_layer is not None:
                if inc_layer not in ALLOWED[layer]:
                    allowed = " and ".join(sorted(ALLOWED[layer]))
                    out.append(f"{where}: {layer} may include only {allowed} of psmc, not {name} ({inc_layer})")
                elif is_model_file(rel) and not model_may_include(name):
                    out.append(f"{where}: model may include only model and errors.hpp of psmc, not {name} "
                               f"({name.split('/')[1]})")
                continue
            if m.group(1) == '"':
                # a file next to this one (e.g. a private header of src/)
                if not (path.parent / name).exists():
                    out.append(f"{where}: {layer}: quoted include {name} is neither psmc/... nor a file next to it")
                continue
            if name.startswith("CLI/"):
                out.append(f"{where}: {layer}: CLI11 ({name}) is for apps/ only")
            elif layer == "core":
                if not (is_eigen(name) or name in STD_HEADERS):
                    out.append(f"{where}: core may include only core, Eigen and the standard library, not <{name}>")
            elif public and not (is_eigen(name) or is_yaml(name) or name in STD_HEADERS):
                out.append(f"{where}: public {layer} header may include only psmc, Eigen, yaml-cpp and the "
                           f"standard library, not <{name}> (a PRIVATE dependency of {TARGET[layer]})")
    return out


def main(argv):
    root = pathlib.Path(argv[1] if len(argv) > 1 else pathlib.Path(__file__).resolve().parent.parent).resolve()
    files = []
    for top in ("include/psmc", "src", "apps"):
        d = root / top
        if d.is_dir():
            files += sorted(p for p in d.rglob("*") if p.suffix in (".hpp", ".h", ".cpp", ".cc") and p.is_file())
    if not files:
        print(f"check_includes: no sources under {root}", file=sys.stderr)
        return 2
    violations = []
    for p in files:
        violations += check_file(root, p)
    for v in violations:
        print(v)
    if violations:
        print(f"check_includes: {len(violations)} violation(s) of the include rules (docs/layout.md)")
        return 1
    print(f"check_includes: {len(files)} files follow the include rules")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

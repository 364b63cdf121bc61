#!/bin/sh
# The install is relocatable (README.md, "Using the library"; docs/layout.md): installs the build
# into a temporary prefix, MOVES the prefix, then, from the moved prefix alone,
#   1. no installed file names the source or the build tree;
#   2. builds examples/ (README's snippet, the embedded loop, the ros2_control-style sketch) with -DCMAKE_PREFIX_PATH=<moved prefix>, compiled with
#      the installed headers, not the source tree's include/, and linked to the installed libraries;
#   3. runs them (the loop for 0.3 s), and the installed `psmc --version` and a short `psmc run` of an installed scenario,
#      with no PSMC_* variable set and from a directory outside the source tree;
#   4. hides <moved prefix>/share/psmc: the same run must then fail (the data came from the prefix,
#      not from the source tree, which the installed files cannot know).
# With static libraries (PSMC_SHARED=OFF) the example, not in <prefix>/bin, runs with PSMC_DATA_DIR.
# Also checks that README.md shows examples/readme_snippet.cpp exactly.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR CMAKE   (ctest `install`, tests/CMakeLists.txt)
set -eu
build=$(cd "$1" && pwd -P)
src=$(cd "$2" && pwd -P)
cmake=$3
t0=$(date +%s)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/psmc_install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install_test: FAILED: $*"; exit 1; }
# no psmc variable may point anywhere (PSMC_DATA_DIR, PSMC_MODELS_DIR, PSMC_SCENARIOS_DIR, ...)
for v in $(env | sed -n 's/^\(PSMC_[A-Z_]*\)=.*/\1/p'); do unset "$v"; done

"$cmake" --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }
mv "$tmp/prefix" "$tmp/moved"
p="$tmp/moved"
echo "install_test: installed and moved to $p"

# 1. nothing installed knows the source or the build tree
if grep -rlF -e "$src" -e "$build" "$p"; then fail "the installed files above name $src or $build"; fi
for d in bin/psmc include/psmc/control/controller.hpp share/psmc/models/compact4.urdf share/psmc/scenarios/step.yaml share/psmc/studies/lambda_sweep.yaml; do
  [ -e "$p/$d" ] || fail "$d not installed"
done
[ -e "$p/share/psmc/tools/check_includes.py" ] && fail "the developer tool check_includes.py is installed"
config=$(find "$p" -name psmcConfig.cmake)
[ -n "$config" ] || fail "no psmcConfig.cmake"

# 2. the example against the moved prefix only
"$cmake" -S "$src/examples" -B "$tmp/example" -DCMAKE_PREFIX_PATH="$p" -DCMAKE_BUILD_TYPE=Release \
  > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "configuring examples/"; }
grep -q "^psmc_DIR:PATH=$p/" "$tmp/example/CMakeCache.txt" || { grep psmc_DIR "$tmp/example/CMakeCache.txt"; fail "psmc not found in the moved prefix"; }
"$cmake" --build "$tmp/example" --verbose > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "building examples/"; }
compile=$(grep 'readme_snippet.cpp.o -c' "$tmp/build.log" || true)
[ -n "$compile" ] || { cat "$tmp/build.log"; fail "no compile line in the example's build log"; }
echo "install_test: compile line: $compile"
case "$compile" in *"$src/include"*) fail "the example was compiled with the source tree's include/";; esac
case "$compile" in *"$p/include"*) ;; *) fail "the example was not compiled with $p/include";; esac
# shared libraries (the default): the example loads them from the moved prefix and finds the data
# from libpsmc_io's location; static ones (PSMC_SHARED=OFF): the example, outside <prefix>/bin,
# needs PSMC_DATA_DIR (docs/layout.md)
if [ -n "$(find "$p" -name 'libpsmc_io.so*')" ]; then
  shared=1
  libs=$(ldd "$tmp/example/readme_snippet" | grep psmc || true)
  echo "$libs"
  echo "$libs" | grep -q "libpsmc_io.*=> $p/" || fail "the example does not load libpsmc_io from $p"
  echo "$libs" | grep -qF "$build" && fail "the example loads a library of the build tree"
  example_env=""
else
  shared=0
  echo "install_test: static libraries: the example runs with PSMC_DATA_DIR=$p/share/psmc"
  example_env="PSMC_DATA_DIR=$p/share/psmc"
fi

# 3. run from outside the source tree
cd "$tmp"
env $example_env "$tmp/example/readme_snippet" > "$tmp/example.out" 2>&1 || { cat "$tmp/example.out"; fail "the example"; }
cat "$tmp/example.out"
grep -q 'tau_m' "$tmp/example.out" || fail "the example printed no tau_m"
# the embedded loop (0.3 s at 1 kHz) and the ros2_control-style wrapper
env $example_env "$tmp/example/embedded_loop" 0.3 > "$tmp/loop.out" 2>&1 || { cat "$tmp/loop.out"; fail "embedded_loop"; }
cat "$tmp/loop.out"
grep -q 'update() \[us\]: median' "$tmp/loop.out" || fail "embedded_loop reported no update() time"
# the embedded loop on the shipped 7-DOF arm with the gains the installed psmc tune designs for it
"$p/bin/psmc" tune --urdf "$p/share/psmc/models/sea7.urdf" --actuators "$p/share/psmc/models/sea7.yaml" \
  --out "$tmp/sea7_gains.yaml" > "$tmp/tune.log" 2>&1 || { cat "$tmp/tune.log"; fail "psmc tune of the installed sea7"; }
env $example_env "$tmp/example/embedded_loop" 0.3 "$p/share/psmc/models/sea7.urdf" "$p/share/psmc/models/sea7.yaml" \
  "$tmp/sea7_gains.yaml" > "$tmp/loop7.out" 2>&1 || { cat "$tmp/loop7.out"; fail "embedded_loop on sea7"; }
cat "$tmp/loop7.out"
grep -q 'p99.99 .*(sea7, k = 7)' "$tmp/loop7.out" || fail "embedded_loop on sea7 reported no update() time"
env $example_env "$tmp/example/ros2_style_controller" > "$tmp/ros2.out" 2>&1 || { cat "$tmp/ros2.out"; fail "ros2_style_controller"; }
grep -q 'ros2-style controller: 4 samples' "$tmp/ros2.out" || { cat "$tmp/ros2.out"; fail "ros2_style_controller output"; }
version=$("$p/bin/psmc" --version) || fail "psmc --version"
[ "$version" = "psmc $(sed -n 's/^project(psmc VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")" ] || fail "psmc --version said '$version'"
echo "install_test: $version"
"$p/bin/psmc" run "$p/share/psmc/scenarios/step.yaml" --set duration=0.2 --out "$tmp/run" > "$tmp/run.log" 2>&1 ||
  { cat "$tmp/run.log"; fail "psmc run of the installed step.yaml"; }
[ -s "$tmp/run/step.csv" ] || { ls -l "$tmp/run"; fail "psmc run wrote no step.csv"; }
echo "install_test: psmc run step.yaml (0.2 s) from the moved prefix: ok"
# psmc plot draws with the installed tools/plot_run.py (when a Python with matplotlib is there)
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  "$p/bin/psmc" plot "$tmp/run" > "$tmp/plot.log" 2>&1 || { cat "$tmp/plot.log"; fail "psmc plot of the run from the moved prefix"; }
  [ -s "$tmp/run/plots/step_positions.png" ] || { ls -l "$tmp/run/plots"; fail "psmc plot drew no step_positions.png"; }
  echo "install_test: psmc plot from the moved prefix: ok"
fi
# the Python package (when it was built) from the moved prefix
pydir="$p/lib/python3/dist-packages"
if [ -d "$pydir/psmc" ]; then
  PYTHONPATH="$pydir" /usr/bin/python3 -c "import psmc; r = psmc.Robot.load(); assert r.k == 4; psmc.design_lq(r)" \
    > "$tmp/python.log" 2>&1 || { cat "$tmp/python.log"; fail "import psmc from the moved prefix"; }
  echo "install_test: import psmc from the moved prefix: ok"
fi

# 4. without the prefix's data nothing is found: no fallback to the source tree
mv "$p/share/psmc" "$p/share/psmc.hidden"
if "$p/bin/psmc" run "$p/share/psmc.hidden/scenarios/step.yaml" --set duration=0.2 --out "$tmp/run2" > "$tmp/run2.log" 2>&1; then
  cat "$tmp/run2.log"; fail "psmc run found the robot without <prefix>/share/psmc"
fi
grep -q "$p/share/psmc/models" "$tmp/run2.log" || { cat "$tmp/run2.log"; fail "the message does not name $p/share/psmc/models"; }
if [ "$shared" = 1 ] && "$tmp/example/readme_snippet" > "$tmp/example2.out" 2>&1; then
  fail "the example found the robot without <prefix>/share/psmc"
fi
echo "install_test: with share/psmc hidden psmc run (and the example, shared) fail: $(head -n 1 "$tmp/run2.log")"
# PSMC_DATA_DIR points elsewhere
PSMC_DATA_DIR="$p/share/psmc.hidden" "$tmp/example/readme_snippet" > /dev/null 2>&1 || fail "the example with PSMC_DATA_DIR"
mv "$p/share/psmc.hidden" "$p/share/psmc"

# README.md shows the example exactly
/usr/bin/python3 - "$src" <<'EOF' || fail "README.md's C++ snippet differs from examples/readme_snippet.cpp"
import sys, pathlib
root = pathlib.Path(sys.argv[1])
readme = (root / "README.md").read_text(encoding="utf-8")
example = (root / "examples" / "readme_snippet.cpp").read_text(encoding="utf-8")
sys.exit(0 if "```cpp\n" + example + "```\n" in readme else 1)
EOF
echo "install_test: ok in $(( $(date +%s) - t0 )) s"

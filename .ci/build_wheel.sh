#!/usr/bin/env bash
# Build a binary wheel of relsph, make it a manylinux wheel with auditwheel (the shared libraries
# outside the manylinux policy, libgomp and any GSL library the engine links, copied into
# relsph.libs), install it into a fresh virtual environment that cannot see the source tree, and
# run a subset of the test suite against the installed wheel, once more with the system's
# libgomp / libgsl / libgslcblas hidden where a private mount namespace can be had (root).
#
# Usage: .ci/build_wheel.sh [OUT]          (OUT: a scratch folder, default build/wheel-check)
#   PYTHON=...   the interpreter that builds the wheel and makes the fresh venv
#                (default: .venv/bin/python, else python3); it needs pip and auditwheel
#                (pip install auditwheel patchelf)
#   WHEEL_TESTS  the test files to run against the wheel (default below)
#   BUILD_DIR    a CMake build folder for the wheel (default: pyproject's, reused)
# Writes OUT/summary.txt (key=value lines: wheel, tag, size_bytes, vendored, tests_rc,
# hidden_rc) and exits non-zero if any step fails. docs/architecture.md ("Packaging") records a
# run; tests/io/test_wheel.py runs this script.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="$(mkdir -p "${1:-$ROOT/build/wheel-check}" && cd "${1:-$ROOT/build/wheel-check}" && pwd)"
if [ -z "${PYTHON:-}" ]; then
  if [ -x "$ROOT/.venv/bin/python" ]; then PYTHON="$ROOT/.venv/bin/python"; else PYTHON=python3; fi
fi
WHEEL_TESTS="${WHEEL_TESTS:-unit/test_packaging.py physics/test_physics_gubser.py io/test_export.py io/test_freezeout_exports.py unit/test_spectra.py}"
# auditwheel and patchelf (a console script of the patchelf wheel) next to the interpreter
PATH="$(dirname "$PYTHON"):$PATH"
export PATH
command -v auditwheel >/dev/null || { echo "build_wheel.sh: auditwheel not found (pip install auditwheel patchelf)" >&2; exit 2; }
command -v patchelf >/dev/null || { echo "build_wheel.sh: patchelf not found (pip install patchelf)" >&2; exit 2; }

rm -rf "$OUT/dist" "$OUT/wheelhouse" "$OUT/venv" "$OUT/tests-copy"
summary="$OUT/summary.txt"
: > "$summary"

echo "== 1. wheel ($("$PYTHON" -c 'import sys; print(sys.version.split()[0])'))"
# The portable options explicitly (a build folder reused from a developer's RELSPH_NATIVE=ON
# build keeps its cached value otherwise). BUILD_DIR: a CMake build folder of its own (default:
# pyproject's build/{wheel_tag}, which `pip install .` also uses, so the engine is not rebuilt).
"$PYTHON" -m pip wheel -q --no-deps "$ROOT" -w "$OUT/dist" \
  -C cmake.define.RELSPH_NATIVE=OFF -C cmake.define.RELSPH_OPENMP=ON -C cmake.define.RELSPH_WERROR=OFF \
  ${BUILD_DIR:+-C "build-dir=$BUILD_DIR"}
raw=$(ls "$OUT"/dist/relsph-*.whl)

echo "== 2. auditwheel"
show=$(auditwheel show "$raw")
echo "$show"
# the best tag the symbols allow: "This constrains the platform tag to "manylinux_2_35_x86_64"."
# (a wheel with only policy libraries: "... consistent with the following platform tag: "...".")
flat=$(echo "$show" | tr '\n' ' ' | tr -s ' ')
plat=$(echo "$flat" | sed -n 's/.*constrains the platform tag to "\([^"]*\)".*/\1/p')
[ -n "$plat" ] || plat=$(echo "$flat" | sed -n 's/.*following platform tag: "\([^"]*\)".*/\1/p')
case "$plat" in
  manylinux_*) ;;
  *) echo "build_wheel.sh: auditwheel show gave no manylinux tag (got '$plat')" >&2; exit 1 ;;
esac
auditwheel repair -w "$OUT/wheelhouse" --plat "$plat" "$raw"
wheel=$(ls "$OUT"/wheelhouse/relsph-*.whl)
vendored=$("$PYTHON" - "$wheel" <<'EOF'
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
print(",".join(sorted(n.split("/", 1)[1] for n in names if n.startswith("relsph.libs/") and n != "relsph.libs/")))
EOF
)
{ echo "wheel=$(basename "$wheel")"; echo "tag=$plat"; echo "size_bytes=$(stat -c %s "$wheel")";
  echo "vendored=$vendored"; } >> "$summary"

echo "== 3. a fresh venv with the repaired wheel"
base=$("$PYTHON" -c 'import sys; print(sys._base_executable)')
"$base" -m venv "$OUT/venv"
VPY="$OUT/venv/bin/python"
"$VPY" -m pip install -q --upgrade pip 2> "$OUT/pip.log" || { cat "$OUT/pip.log" >&2; exit 1; }
"$VPY" -m pip install -q "$wheel" pytest hypothesis 2> "$OUT/pip.log" || { cat "$OUT/pip.log" >&2; exit 1; }
core=$("$VPY" -c 'import relsph._core as c; print(c.__file__)')
case "$core" in
  "$OUT/venv/"*) ;;
  *) echo "build_wheel.sh: relsph._core imported from $core, not the fresh venv" >&2; exit 1 ;;
esac

# Every library the engine needs resolves (no "not found"), and each one outside the libraries a
# manylinux system provides (glibc, libstdc++, libgcc_s) resolves inside the wheel's relsph.libs.
echo "== 4. ldd $core"
ldd "$core" | tee "$OUT/ldd.txt"
if grep -q "not found" "$OUT/ldd.txt"; then echo "build_wheel.sh: unresolved library" >&2; exit 1; fi
libs="$(dirname "$(dirname "$core")")/relsph.libs"
while read -r name _ path _; do
  case "$name" in
    linux-vdso*|libc.so*|libm.so*|libstdc++.so*|libgcc_s.so*|ld-linux*|libpthread.so*|libdl.so*|librt.so*|/*) ;;
    *) case "$(realpath -m "$path")" in
         "$libs"/*) ;;
         *) echo "build_wheel.sh: $name resolves to $path, outside $libs" >&2; exit 1 ;;
       esac ;;
  esac
done < <(grep "=>" "$OUT/ldd.txt")

echo "== 5. tests against the installed wheel: $WHEEL_TESTS"
# The tests and the files they read (pyproject.toml, LICENSE, input/), not python/ and not build/:
# `import relsph` can only find the installed wheel.
mkdir -p "$OUT/tests-copy"
cp -r "$ROOT/tests" "$ROOT/input" "$ROOT/pyproject.toml" "$ROOT/LICENSE" "$OUT/tests-copy/"
rm -rf "$OUT/tests-copy/tests/__pycache__"
cd "$OUT/tests-copy"
set +e
OMP_NUM_THREADS=1 "$VPY" -m pytest -q -p no:cacheprovider $(for t in $WHEEL_TESTS; do echo "tests/$t"; done)
rc=$?
set -e
echo "tests_rc=$rc" >> "$summary"
[ "$rc" -eq 0 ] || { echo "build_wheel.sh: tests against the wheel failed" >&2; exit 1; }

# The same engine with the system's libgomp, libgsl and libgslcblas replaced by empty files in a
# private mount namespace (the host is unchanged): the wheel must not need them.
echo "== 6. with the system's libgomp / GSL hidden"
hide=""
for lib in libgomp.so.1 libgsl.so libgslcblas.so; do
  for f in $(ldconfig -p | awk -v l="$lib" 'index($1, l) == 1 {print $NF}'); do
    hide="$hide $(readlink -f "$f")"
  done
done
if [ "$(id -u)" = 0 ] && unshare --mount true 2>/dev/null; then
  cat > "$OUT/hidden.sh" <<'EOF_HIDDEN'
# run inside `unshare --mount`: $1 the files to hide, $2 the venv's python
for f in $1; do mount --bind /dev/null "$f" || exit 3; done
# the OpenMP runtime loaded with the engine is the copy in relsph.libs
"$2" -c '
import relsph._core
gomp = sorted({ln.split()[-1] for ln in open("/proc/self/maps") if "libgomp" in ln})
assert gomp and all("relsph.libs" in g for g in gomp), gomp
print("OpenMP runtime:", gomp)
' || exit 4
OMP_NUM_THREADS=2 "$2" -m pytest -q -p no:cacheprovider tests/unit/test_packaging.py tests/physics/test_physics_gubser.py
EOF_HIDDEN
  set +e
  unshare --mount bash "$OUT/hidden.sh" "$hide" "$VPY"
  hrc=$?
  set -e
  echo "hidden=$(printf '%s\n' $hide | sort -u | paste -sd,)" >> "$summary"
  echo "hidden_rc=$hrc" >> "$summary"
  [ "$hrc" -eq 0 ] || { echo "build_wheel.sh: tests with the system libraries hidden failed" >&2; exit 1; }
else
  echo "hidden_rc=skipped (needs root and unshare --mount)" >> "$summary"
fi
echo "== summary ($summary)"
cat "$summary"

# What the MPI end-to-end scripts share (sourced after `snapmc`, `have_mpi` are set): the skip
# rule, a scratch folder, mpirun as this user may run it, and the one-error check.
# Exit 77 (CTest: skipped) when the build has no MPI or mpirun is missing.
if [ "$have_mpi" != "ON" ]; then echo "SKIPPED: snapmc was built without MPI (apt-get install libopenmpi-dev openmpi-bin)"; exit 77; fi
if ! command -v mpirun >/dev/null; then echo "SKIPPED: mpirun not found (apt-get install openmpi-bin)"; exit 77; fi
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok: $*"; }
as_root=(); [ "$(id -u)" -eq 0 ] && as_root=(--allow-run-as-root)
run() { local p="$1"; shift; mpirun "${as_root[@]}" --oversubscribe -n "$p" "$snapmc" "$@"; }
# check_error P EXPECTED ARGS...: under -n P, `snapmc ARGS -o $tmp/keep.ply` fails with one error
# line matching EXPECTED, leaves the existing output as it was and no temporary beside it
check_error() {
  local p="$1" want="$2"; shift 2
  echo "keep me" > "$tmp/keep.ply"
  run "$p" "$@" -o "$tmp/keep.ply" >/dev/null 2>"$tmp/err" && fail "-n $p accepted: $*"
  [ "$(grep -c '^snapmc: error: ' "$tmp/err")" -eq 1 ] && grep -q "^snapmc: error: .*$want" "$tmp/err" \
    || fail "-n $p $*: expected one error line with '$want', got: $(cat "$tmp/err")"
  grep -q "MPI_ABORT" "$tmp/err" && fail "-n $p $*: the processes aborted instead of agreeing on the error: $(cat "$tmp/err")"
  [ "$(cat "$tmp/keep.ply")" = "keep me" ] || fail "$*: the existing output changed"
  [ -z "$(find "$tmp" -maxdepth 1 -name 'keep.ply?*')" ] || fail "$*: a temporary was left"
}

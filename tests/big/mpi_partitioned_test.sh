#!/usr/bin/env bash
# Partitioned unstructured meshes under MPI end to end: `mpirun -n P snapmc mesh PIECES.pvtu`
# writes the one-process output of the same pieces byte for byte for P = 1, 2, 3, 4, 7 (more
# processes than pieces: empty processes), with and without SnapMC, every duplicate policy, PLY,
# STL, OFF, OBJ; the pieces' surface is the unpartitioned mesh's; --stats-json counts add up;
# .pvtp pieces; errors (no ghost cells, a missing piece, a plain .vtu) stop every process;
# and pieces whose output depends on the halo exchange of ghost points' labels.
# The pieces are ParaView's own (tests/data/partitioned/make_pieces.py).
# Exit 77 (CTest: skipped) when the build has no MPI or mpirun is missing.
set -u
snapmc="$(realpath "$1")"; data="$(realpath "$2")"; have_mpi="${3:-OFF}"
# shellcheck source=mpi_common.sh
. "$(dirname "$(realpath "$0")")/mpi_common.sh"
parts="$data/partitioned"
json() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"; }
# the mesh counts of two --stats-json files, compared without starting python (slow under pyenv)
counts_of() { sed '/"quality"/q' "$1" | grep -oE '"(triangles|vertices|snapped_vertices|duplicate_pairs|boundary_triangles|cells_meshed)": [0-9]+'; }
same_counts() { [ "$(counts_of "$1")" = "$(counts_of "$2")" ] && [ -n "$(counts_of "$1")" ]; }

# --- byte identity with one process, for every process count
n=0
# `steps` is the gyroid in quarters: points exactly on 0.5 everywhere (flat faces, duplicate
# pairs across pieces) and, at 0.45, a snap for most points near the surface
dups=0
for case in "tets 0.3 gyroid" "tets -0.7 gyroid" "tets 0.5 steps" "tets 0.45 steps" "mixed 0.5 tangle"; do
  set -- $case; name="$1"; iso="$2"; field="$3"; in="$parts/$name.pvtu"
  for opts in "" "--snap 0.3" "--snap 0.3 --duplicates keep-one" "--snap 0.5 --duplicates drop-both"; do
    fmts="ply"; [ "$opts" = "--snap 0.3" ] && fmts="ply stl"
    for fmt in $fmts; do
      # shellcheck disable=SC2086
      "$snapmc" mesh "$in" --iso "$iso" --field "$field" $opts --stats-json "$tmp/ref.json" -o "$tmp/ref.$fmt" 2>"$tmp/err" \
        || fail "one process: $in $opts: $(cat "$tmp/err")"
      dups=$((dups + $(json "$tmp/ref.json" duplicate_pairs)))
      for p in 1 2 3 4 7; do
        # shellcheck disable=SC2086
        run "$p" mesh "$in" --iso "$iso" --field "$field" $opts -o "$tmp/p.$fmt" >/dev/null 2>"$tmp/err" \
          || fail "-n $p: $in $opts: $(cat "$tmp/err")"
        cmp -s "$tmp/ref.$fmt" "$tmp/p.$fmt" || fail "-n $p differs: $in --iso $iso --field $field $opts .$fmt"
        n=$((n + 1))
      done
    done
  done
done
[ "$dups" -gt 0 ] || fail "no duplicate pairs in any case: the duplicate policies went untested"
ok "$n MPI outputs of ParaView's pieces byte-identical to one process (5 meshes/fields/isovalues x 4 option sets, +stl, x P = 1 2 3 4 7; $dups duplicate triangle pairs)"

# pieces made to need the halo (make_partitioned.py): snapping everywhere and flat faces whose
# pairs a ghost cell's outer point decides; with and without global cell ids
python3 "$(dirname "$(realpath "$0")")/make_partitioned.py" "$tmp/pp" || fail "making the snapping pieces"
m=0
for in in "$tmp/pp/snap.pvtu" "$tmp/pp/snap_noids.pvtu" "$tmp/pp/poly.pvtu"; do
  for iso in 1.0 1.5; do
    for opts in "--snap 0.3 --duplicates keep-one" "--snap 0.5 --duplicates drop-both" "--snap 0.3"; do
      # shellcheck disable=SC2086
      "$snapmc" mesh "$in" --iso "$iso" $opts --stats-json "$tmp/ref.json" -o "$tmp/ref.ply" 2>"$tmp/err" || fail "one process: $in $opts: $(cat "$tmp/err")"
      for p in 2 3 4 7; do
        # shellcheck disable=SC2086
        run "$p" mesh "$in" --iso "$iso" $opts --stats-json "$tmp/p.json" -o "$tmp/p.ply" >/dev/null 2>"$tmp/err" \
          || fail "-n $p: $in $opts: $(cat "$tmp/err")"
        cmp -s "$tmp/ref.ply" "$tmp/p.ply" || fail "-n $p differs: $in --iso $iso $opts"
        same_counts "$tmp/ref.json" "$tmp/p.json" || fail "-n $p: counts differ: $in --iso $iso $opts"
        m=$((m + 1))
      done
    done
  done
done
ok "$m outputs of halo-dependent pieces (tets with and without cell ids, cube polyhedra; a point no cell uses in every piece) byte-identical, counts equal (they differ if ghost labels are not exchanged)"
# a polyhedron outside the catalogue: its generated table comes from a sample cell, so several
# processes are refused; one process (under mpirun or not) meshes it
"$snapmc" mesh "$tmp/pp/poly_odd.pvtu" --iso 1.5 --snap 0.3 -o "$tmp/ref.ply" >/dev/null 2>&1 || fail "poly_odd, one process"
run 1 mesh "$tmp/pp/poly_odd.pvtu" --iso 1.5 --snap 0.3 -o "$tmp/p.ply" >/dev/null 2>&1 || fail "poly_odd, -n 1"
cmp -s "$tmp/ref.ply" "$tmp/p.ply" || fail "poly_odd: -n 1 differs"
check_error 2 "polyhedra of a type with no catalogue table" mesh "$tmp/pp/poly_odd.pvtu" --iso 1.5
# a plain .vtu under mpirun -n 1 is meshed in memory, as without mpirun
"$snapmc" mesh "$parts/tets.vtu" --iso 0.3 --snap 0.3 -o "$tmp/ref.ply" >/dev/null 2>&1 || fail "tets.vtu"
run 1 mesh "$parts/tets.vtu" --iso 0.3 --snap 0.3 -o "$tmp/p.ply" >/dev/null 2>&1 || fail "tets.vtu under -n 1"
cmp -s "$tmp/ref.ply" "$tmp/p.ply" || fail "tets.vtu under -n 1 differs"
ok "a non-catalogue polyhedron: one process meshes it, two are refused; a .vtu under mpirun -n 1"

tets="$parts/tets.pvtu"
"$snapmc" mesh "$tets" --iso 0.3 --snap 0.3 --ascii -o "$tmp/ref.ply" || fail "ascii one process"
run 3 mesh "$tets" --iso 0.3 --snap 0.3 --ascii -o "$tmp/p.ply" >/dev/null || fail "ascii -n 3"
cmp -s "$tmp/ref.ply" "$tmp/p.ply" || fail "ASCII PLY under -n 3 differs"
for fmt in off obj; do
  "$snapmc" mesh "$tets" --iso 0.3 --snap 0.3 -o "$tmp/ref.$fmt" || fail "$fmt one process"
  run 2 mesh "$tets" --iso 0.3 --snap 0.3 -o "$tmp/p.$fmt" >/dev/null || fail "$fmt -n 2"
  cmp -s "$tmp/ref.$fmt" "$tmp/p.$fmt" || fail "${fmt^^} under -n 2 differs"
done
ok "ASCII PLY, OFF and OBJ byte-identical"

# --- the pieces' surface is the unpartitioned mesh's: the same counts (the global ids renumber
# the points, so the bytes differ), and --stats-json counts reduced over processes
for pair in "tets 0.3" "mixed 0.5" "tets 0.45 --field steps"; do
  set -- $pair
  name="$1" iso="$2"; shift 2
  "$snapmc" mesh "$parts/$name.vtu" --iso "$iso" "$@" --snap 0.3 --stats-json "$tmp/vtu.json" -o "$tmp/vtu.ply" >/dev/null || fail "$name.vtu"
  "$snapmc" mesh "$parts/$name.pvtu" --iso "$iso" "$@" --snap 0.3 --stats-json "$tmp/one.json" -o "$tmp/one.ply" >/dev/null || fail "$name.pvtu"
  run 3 mesh "$parts/$name.pvtu" --iso "$iso" "$@" --snap 0.3 --stats-json "$tmp/three.json" -o "$tmp/three.ply" >/dev/null || fail "$name -n 3"
  python3 - "$tmp/vtu.json" "$tmp/one.json" "$tmp/three.json" <<'PY' || fail "$name $*: counts differ"
import json, sys
vtu, one, three = (json.load(open(p)) for p in sys.argv[1:])
keys = ("triangles", "vertices", "snapped_vertices", "cells_meshed", "boundary_triangles", "duplicate_pairs",
        "skipped_degenerate_cells", "mirrored_cells")
for k in keys:
    assert vtu[k] == one[k], ("the .vtu and its pieces", k, vtu[k], one[k])
for k in keys + ("polyhedron_types", "skipped_nonfinite_cells"):
    assert one[k] == three[k], ("one process and -n 3", k, one[k], three[k])
assert three["processes"] == 3 and three["ghost_cells"] > 0, three
PY
done
ok "the pieces give the unpartitioned mesh's counts; --stats-json reduced over processes"

# --- .pvtp: one piece per process with vertices; ParaView reads them all
run 2 mesh "$tets" --iso 0.3 --snap 0.3 -o "$tmp/out.pvtp" >/dev/null 2>"$tmp/err" || fail ".pvtp: $(cat "$tmp/err")"
want=$("$snapmc" quality "$tmp/ref.ply" --json 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["meshes"][0]["quality"]["triangles"])')
total=0; pieces=0
for src in $(grep -o 'Source="[^"]*"' "$tmp/out.pvtp" | sed 's/Source="//; s/"$//'); do
  t=$("$snapmc" quality "$tmp/$src" --json 2>/dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["meshes"][0]["quality"]["triangles"])') || fail "piece $src unreadable"
  total=$((total + t)); pieces=$((pieces + 1))
done
[ "$pieces" -eq 2 ] && [ "$total" -eq "$want" ] || fail ".pvtp: $pieces pieces hold $total triangles, the surface $want"
ok ".pvtp: $pieces pieces, $total triangles"

# --- errors: one message on every process, nothing written, an existing output untouched
# pieces without ghost cells: meshable on one process, refused on several
"$snapmc" mesh "$parts/noghost.pvtu" --iso 0.3 --snap 0.3 --stats-json "$tmp/ng.json" -o "$tmp/ng.ply" >/dev/null 2>&1 \
  || fail "no ghosts, one process"
"$snapmc" mesh "$tets" --iso 0.3 --snap 0.3 --stats-json "$tmp/g.json" -o "$tmp/g.ply" >/dev/null 2>&1 || fail "tets, one process"
[ "$(json "$tmp/ng.json" triangles)" = "$(json "$tmp/g.json" triangles)" ] \
  || fail "the pieces without ghost cells give another surface on one process"
check_error 2 "need a layer of ghost cells" mesh "$parts/noghost.pvtu" --iso 0.3 --snap 0.3
# a missing piece
mkdir -p "$tmp/cut" && cp -r "$parts/tets" "$parts/tets.pvtu" "$tmp/cut/" && rm "$tmp/cut/tets/tets_2.vtu"
check_error 3 "tets_2.vtu" mesh "$tmp/cut/tets.pvtu" --iso 0.3
check_error 2 "must come partitioned" mesh "$parts/tets.vtu" --iso 0.3
check_error 2 "--manifold needs the whole surface" mesh "$tets" --iso 0.3 --snap 0.3 --manifold
check_error 2 "no point field 'nope'" mesh "$tets" --iso 0.3 --field nope
ok "errors on any process: one message, nothing written"

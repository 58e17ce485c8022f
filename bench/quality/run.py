#!/usr/bin/env python3
"""Triangle quality of SnapMC against mesh-improvement alternatives, in one run on one machine.

For each shared volume (at the isovalues of bench/identity/hash_outputs.sh) and each shared
tetrahedral mesh, meshes:
  extended MC      `snapmc mesh --iso V` (no snapping): the reference surface of every distance
  SnapMC           `--snap 0.3`
  + manifold       `--snap 0.3 --manifold`
  + improve        `--snap 0.3 --manifold --improve` (only if `snapmc mesh --help` lists --improve)
  CGAL remesh      isotropic_remeshing of the `+ manifold` surface (bench_quality remesh)
  CGAL smooth      angle_and_area_smoothing of it (bench_quality smooth)
  CGAL relax       tangential_relaxation of it (bench_quality relax)
and reports, per output: triangles, min/max angle, % of triangles whose smallest angle is < 20 and
< 30 degrees, degenerate triangles, non-manifold edges, the directed Hausdorff distances output ->
reference and reference -> output in grid units (`snapmc quality OUT --ref REF --json --unit U`,
which measures both directions), and the time as a ratio to SnapMC's own `mesh_s` in the same run
(best of --repeat). One markdown table per data set family; side-by-side angle histograms of one
case (`--svg-case`) as SVG files in the output folder.

usage: bench/quality/run.py [--build BUILD] [--data DATA] [--quick] [--only NAME[,NAME...]]
                            [--repeat N] [--threads T] [--out DIR] [--svg-case NAME]
                            [--samples-per-triangle S] [--timeout SECONDS] [--improve-args=ARGS]
                            [--cgal-input manifold|drop-pillows] [--keep-meshes] [--list]
"""
import argparse, json, os, re, shlex, shutil, signal, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.abspath(__file__))
GAMMA = "0.3"

# name, file under volumes/, isovalue (bench/identity/hash_outputs.sh)
VOLUMES = [
    ("aneurism", "aneurism/aneurism_256x256x256_uint8.nhdr", "100.5"),
    ("bonsai", "bonsai/bonsai_256x256x256_uint8.nhdr", "30"),
    ("engine", "engine/engine_256x256x128_uint8.nhdr", "100"),
    ("fuel", "fuel/fuel_64x64x64_uint8.nhdr", "80"),
    ("silicium", "silicium/silicium_98x34x34_uint8.nhdr", "130.5"),
    ("marschner_lobb_u8", "marschner_lobb/marschner_lobb_41x41x41_uint8.nhdr", "100"),
    ("marschner_lobb_f32", "marschner_lobb/marschner_lobb_41x41x41_float32.nhdr", "0.5"),
    ("skull_cgal", "skull_cgal/skull_cgal_64x64x64_float32.nhdr", "2.9"),
    ("nucleon", "nucleon/nucleon_41x41x41_uint8.nhdr", "100"),
    ("neghip", "neghip/neghip_cropped_64x64x64_uint8.nhdr", "100"),
    ("hydrogen_orbital", "hydrogen_orbital/hydrogen_orbital_64x64x64_float32.nhdr", "0.1"),
    ("headsq", "headsq/headsq_64x64x93_int16.nhdr", "1000"),
]
# name, file under meshes/, point field ("" = the first), isovalue
MESHES = [
    ("sphere_radius", "gmsh/sphere.vtu", "radius", "0.3"),
    ("sphere_gyroid", "gmsh/sphere.vtu", "gyroid", "0"),
    ("box_radius", "gmsh/box.vtu", "radius", "0.4"),
    ("box_gyroid", "gmsh/box.vtu", "gyroid", "0"),
    ("Tetrahedron", "vtk-data/Tetrahedron.vtu", "DistanceToCenter", "0.5"),
    ("tetraMesh", "vtk-data/tetraMesh.vtk", "", "2"),
]
QUICK = {"fuel", "silicium", "marschner_lobb_u8", "marschner_lobb_f32", "sphere_radius", "sphere_gyroid"}
CGAL_OPS = [("cgal-remesh", "remesh", "CGAL isotropic_remeshing"), ("cgal-smooth", "smooth", "CGAL angle smoothing"),
            ("cgal-relax", "relax", "CGAL tangential_relaxation")]


class CaseFailed(Exception):
    pass


def run(cmd, timeout):
    """Runs cmd; returns stdout. Raises CaseFailed with a one-line reason (crash, timeout, error)."""
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise CaseFailed(f"timed out after {timeout:g} s")
    except OSError as e:
        raise CaseFailed(f"cannot run {cmd[0]}: {e}")
    if r.returncode < 0:
        try:
            sig = signal.Signals(-r.returncode).name
        except ValueError:
            sig = f"signal {-r.returncode}"
        raise CaseFailed(f"crashed ({sig})")
    if r.returncode != 0:
        msg = ""
        try:  # bench_quality reports its failures as JSON
            msg = json.loads(r.stdout).get("error", "")
        except (ValueError, AttributeError):
            pass
        msg = msg or (r.stderr.strip().splitlines() or [f"exit status {r.returncode}"])[-1]
        raise CaseFailed(msg[:200])
    return r.stdout


def nhdr_unit(path):
    """Smallest grid spacing of an NRRD header (the CLI's grid unit)."""
    unit = 1.0
    for line in open(path, errors="replace"):
        m = re.match(r"\s*spacings\s*:\s*(.*)", line)
        if m:
            vals = [float(x) for x in m.group(1).split() if x.lower() != "nan"]
            unit = min(vals) if vals else 1.0
        m = re.match(r"\s*space directions\s*:\s*(.*)", line)
        if m:
            vecs = re.findall(r"\(([^)]*)\)", m.group(1))
            lens = [sum(float(c) ** 2 for c in v.split(",")) ** 0.5 for v in vecs]
            if lens:
                unit = min(lens)
    return unit


def default_data():
    """shared/data beside the checkout (/work/main -> /work/shared), or one level up for a worktree
    (/work/wt/NAME -> /work/shared)."""
    for up in (3, 4):
        d = os.path.normpath(os.path.join(HERE, *[".."] * up, "shared", "data"))
        if os.path.isdir(d):
            return d
    return os.path.normpath(os.path.join(HERE, "..", "..", "..", "shared", "data"))


def pct_below(hist, deg):
    counts, b = hist["counts"], hist["bin_degrees"]
    total = sum(counts)
    if not total:
        return None
    n = sum(c for i, c in enumerate(counts) if (i + 1) * b <= deg + 1e-9)
    return 100.0 * n / total


class Bench:
    def __init__(self, a):
        self.a = a
        self.snapmc = os.path.join(a.build, "cli", "snapmc")
        self.bq = os.path.join(a.build, "bench", "quality", "bench_quality")
        self.missing_tools = []
        if not os.access(self.snapmc, os.X_OK):
            sys.exit(f"run.py: {self.snapmc} is not built (cmake --build {a.build} --target snapmc)")
        if not os.access(self.bq, os.X_OK):
            self.missing_tools.append(f"{self.bq} is not built (cmake --build {a.build} --target bench_quality): "
                                      "CGAL rows report it")
            self.bq = None
        help_text = subprocess.run([self.snapmc, "mesh", "--help"], capture_output=True, text=True).stdout
        self.improve = a.improve_args.split() if a.improve_args else (["--improve"] if re.search(
            r"(^|\s)--improve\b", help_text) else None)
        self.methods = [("extended", "extended MC (reference)"), ("snap", f"SnapMC γ={GAMMA}"),
                        ("manifold", "+ manifold")]
        # CGAL's input: the --manifold surface, or (--cgal-input drop-pillows) that surface without
        # its pillows, which is then a row of its own
        self.cgal_from = "manifold" if a.cgal_input == "manifold" else "nopillows"
        if self.cgal_from == "nopillows":
            self.methods.append(("nopillows", "+ manifold + drop-pillows"))
        if self.improve:
            self.methods.append(("improve", "+ manifold + improve"))
        self.methods += [(k, label) for k, _, label in CGAL_OPS]

    def mesh(self, src, iso, field, out, extra):
        """Best of --repeat `snapmc mesh` runs: returns its stats JSON with mesh_s = the best."""
        js = out + ".json"
        cmd = [self.snapmc, "mesh", src, "--iso", iso, "-o", out, "--stats-json", js, "--threads",
               str(self.a.threads)] + (["--field", field] if field else []) + extra
        best = None
        for _ in range(self.a.repeat):
            run(cmd, self.a.timeout)
            with open(js) as f:
                st = json.load(f)
            if best is None or st["mesh_s"] < best["mesh_s"]:
                best = st
        return best

    def quality(self, out, ref, unit):
        cmd = [self.snapmc, "quality", out, "--json", "--unit", repr(unit), "--samples-per-triangle",
               str(self.a.samples_per_triangle)] + (["--ref", ref] if ref else [])
        m = json.loads(run(cmd, self.a.timeout))["meshes"][0]
        return m["quality"], m.get("reference")

    def row(self, q, dist, seconds, extra=None):
        r = {"status": "ok", "triangles": q["triangles"], "min_angle": q["min_angle_deg"],
             "max_angle": q["max_angle_deg"], "below20": pct_below(q["min_angle_histogram"], 20),
             "below30": pct_below(q["min_angle_histogram"], 30), "degenerate": q["degenerate_triangles"],
             "non_manifold_edges": q["non_manifold_edges"], "seconds": seconds,
             "h_to_ref": dist["to_reference"]["hausdorff"] if dist else 0.0,
             "h_from_ref": dist["from_reference"]["hausdorff"] if dist else 0.0}
        if extra:
            r.update(extra)
        return r

    def case(self, name, src, iso, field, unit, work):
        """All methods on one input; returns {method: row}. A failing method is a failed row."""
        rows = {}
        os.makedirs(work, exist_ok=True)
        ref = os.path.join(work, "extended-MC.ply")
        try:
            st = self.mesh(src, iso, field, ref, [])
            # the reference's own figures: its quality block (grid units), no distance
            q, _ = self.quality(ref, None, unit)
            rows["extended"] = self.row(q, None, st["mesh_s"])
        except CaseFailed as e:
            for k, _ in self.methods:
                rows[k] = {"status": "failed", "error": f"reference (extended MC) failed: {e}"}
            return rows
        outs = {}
        for key, fname, extra in [("snap", f"SnapMC-{GAMMA}.ply", ["--snap", GAMMA]),
                                  ("manifold", f"SnapMC-{GAMMA}-manifold.ply", ["--snap", GAMMA, "--manifold"])] + (
                [("nopillows", f"SnapMC-{GAMMA}-manifold-nopillows.ply",
                  ["--snap", GAMMA, "--manifold", "--drop-pillows"])] if self.cgal_from == "nopillows" else []) + (
                [("improve", f"SnapMC-{GAMMA}-manifold-improve.ply", ["--snap", GAMMA, "--manifold"] + self.improve)]
                if self.improve else []):
            out = os.path.join(work, fname)
            try:
                st = self.mesh(src, iso, field, out, extra)
                q, d = self.quality(out, ref, unit)
                rows[key] = self.row(q, d, st["mesh_s"])
                outs[key] = out
            except CaseFailed as e:
                rows[key] = {"status": "failed", "error": str(e)}
        for key, op, _ in CGAL_OPS:
            if self.bq is None:
                rows[key] = {"status": "failed", "error": "bench_quality not built"}
                continue
            if self.cgal_from not in outs:
                rows[key] = {"status": "failed", "error": f"no SnapMC {self.cgal_from} surface to start from"}
                continue
            out = os.path.join(work, f"{key}.ply")
            try:
                res = json.loads(run([self.bq, op, outs[self.cgal_from], out, "--edge-length", repr(unit),
                                      "--iterations", str(self.a.iterations), "--repeat", str(self.a.repeat)],
                                     self.a.timeout))
                q, d = self.quality(out, ref, unit)
                extra = {k: res[k] for k in ("soup_oriented", "projection_skipped", "input_self_intersects") if k in res}
                rows[key] = self.row(q, d, res["seconds"], extra)
            except CaseFailed as e:
                rows[key] = {"status": "failed", "error": str(e)}
            except (ValueError, KeyError) as e:
                rows[key] = {"status": "failed", "error": f"bench_quality printed no result ({e})"}
        return rows

    def svgs(self, name, work, outdir):
        pairs = [("extended-MC.ply", f"SnapMC-{GAMMA}.ply"),
                 (f"SnapMC-{GAMMA}.ply", f"SnapMC-{GAMMA}-manifold-improve.ply"),
                 (f"SnapMC-{GAMMA}.ply", "cgal-remesh.ply"),
                 (f"SnapMC-{GAMMA}.ply", "cgal-smooth.ply"),
                 (f"SnapMC-{GAMMA}.ply", "cgal-relax.ply")]
        written, skipped = [], []
        for a_, b_ in pairs:
            pa, pb = os.path.join(work, a_), os.path.join(work, b_)
            if not (os.path.exists(pa) and os.path.exists(pb)):
                if "improve" not in b_ or self.improve:
                    skipped.append(f"{a_} vs {b_}: {'no ' + (b_ if os.path.exists(pa) else a_)}")
                continue
            svg = os.path.join(outdir, f"{name}_{a_[:-4]}_vs_{b_[:-4]}.svg")
            try:
                run([self.snapmc, "quality", pa, pb, "--svg", svg], self.a.timeout)
                written.append(svg)
            except CaseFailed as e:
                skipped.append(f"{svg}: {e}")
        return written, skipped


def fmt_num(x, spec):
    return "–" if x is None else format(x, spec)


def print_table(title, cases, results, methods):
    print(f"\n### {title}\n")
    print("| data set | method | triangles | min angle | max angle | < 20° | < 30° | degenerate | non-manifold edges "
          "| H(out→ref) | H(ref→out) | time / SnapMC |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for c in cases:
        name = c[0]
        rows = results.get(name)
        if rows is None:
            continue
        if "missing" in rows:
            print(f"| {name} | – | missing: {rows['missing']} |" + " |" * 9)
            continue
        snap_s = rows.get("snap", {}).get("seconds")
        for key, label in methods:
            r = rows.get(key, {"status": "failed", "error": "not run"})
            if r["status"] != "ok":
                print(f"| {name} | {label} | **failed**: {r['error']} |" + " |" * 9)
                continue
            if key == "snap":
                t = f"1 ({r['seconds']:.3g} s)"
            else:
                t = fmt_num(r["seconds"] / snap_s if snap_s else None, ".2f")
            notes = []
            if r.get("projection_skipped"):
                notes.append("unprojected")
            if r.get("soup_oriented"):
                notes.append("soup re-oriented")
            lab = label + (f" ({', '.join(notes)})" if notes else "")
            ref = key == "extended"
            print(f"| {name} | {lab} | {r['triangles']:,} | {r['min_angle']:.2f}° | {r['max_angle']:.2f}° | "
                  f"{fmt_num(r['below20'], '.2f')} % | {fmt_num(r['below30'], '.2f')} % | {r['degenerate']:,} | "
                  f"{r['non_manifold_edges']:,} | {'–' if ref else format(r['h_to_ref'], '.3f')} | "
                  f"{'–' if ref else format(r['h_from_ref'], '.3f')} | {t} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    ap.add_argument("--data", default=os.environ.get("SNAPMC_DATA", default_data()),
                    help="folder holding volumes/ and meshes/ (default: shared/data beside the checkout, or "
                         "beside the folder of worktrees)")
    ap.add_argument("--quick", action="store_true", help="fuel, silicium, marschner_lobb, sphere.vtu only")
    ap.add_argument("--only", default="", help="comma-separated data set names (see --list)")
    ap.add_argument("--list", action="store_true", help="list the data set names and exit")
    ap.add_argument("--repeat", type=int, default=1, help="best of N for every timed step (default 1)")
    ap.add_argument("--threads", type=int, default=1,
                    help="snapmc mesh threads (default 1: CGAL's operations are sequential)")
    ap.add_argument("--iterations", type=int, default=3, help="CGAL iterations (default 3)")
    ap.add_argument("--out", default="", help="output folder for SVGs and results.json (default: a new temp dir)")
    ap.add_argument("--svg-case", default="fuel", help="data set whose angle histograms are drawn (default fuel)")
    ap.add_argument("--samples-per-triangle", type=float, default=10, help="distance face samples (default 10)")
    ap.add_argument("--timeout", type=float, default=120,
                    help="seconds per process before it is a failed row (default 120: headsq remeshing never ends)")
    ap.add_argument("--improve-args", default="",
                    help="arguments for the improve column instead of '--improve' (forces the column)")
    ap.add_argument("--cgal-input", choices=["manifold", "drop-pillows"], default="manifold",
                    help="surface CGAL starts from: `--snap 0.3 --manifold` (default) or that with --drop-pillows "
                         "(CGAL 5.5.1's isotropic_remeshing crashes on pillows, closed two-triangle pieces)")
    ap.add_argument("--keep-meshes", action="store_true", help="keep every output mesh in OUT/meshes")
    a = ap.parse_args()
    if a.repeat < 1 or a.iterations < 1:
        sys.exit("run.py: --repeat and --iterations must be >= 1")
    all_names = [v[0] for v in VOLUMES] + [m[0] for m in MESHES]
    if a.list:
        print("\n".join(all_names))
        return
    only = set(x for x in a.only.split(",") if x)
    unknown = only - set(all_names)
    if unknown:
        sys.exit(f"run.py: unknown data set(s) {', '.join(sorted(unknown))}; known: {', '.join(all_names)}")
    chosen = lambda n: (not only or n in only) and (not a.quick or n in QUICK)

    b = Bench(a)
    for m in b.missing_tools:
        print(f"run.py: {m}", file=sys.stderr)
    if b.improve:
        print(f"run.py: `snapmc mesh` has --improve: column '+ manifold + improve' uses {' '.join(b.improve)}",
              file=sys.stderr)
    else:
        print("run.py: `snapmc mesh --help` lists no --improve: no improve column", file=sys.stderr)
    outdir = os.path.abspath(a.out) if a.out else tempfile.mkdtemp(prefix="snapmc_quality_")
    os.makedirs(outdir, exist_ok=True)
    workroot = os.path.join(outdir, "meshes")
    data = os.path.abspath(a.data)
    if not os.path.isdir(data):
        print(f"run.py: no shared data at {data} (--data)", file=sys.stderr)

    results, svg_written, svg_notes = {}, [], []
    t_start = time.time()
    vol_cases = [(n, os.path.join(data, "volumes", f), iso, "") for n, f, iso in VOLUMES if chosen(n)]
    mesh_cases = [(n, os.path.join(data, "meshes", f), iso, fld) for n, f, fld, iso in MESHES if chosen(n)]
    for name, src, iso, field in vol_cases + mesh_cases:
        t0 = time.time()
        if not os.path.exists(src):
            results[name] = {"missing": f"{src} not found"}
            print(f"run.py: {name}: MISSING {src}", file=sys.stderr)
            continue
        if src.endswith(".nhdr"):
            unit = nhdr_unit(src)
        else:
            try:
                unit = float(run([b.bq, "cell-size", src], a.timeout)) if b.bq else None
            except (CaseFailed, ValueError) as e:
                unit = None
                print(f"run.py: {name}: cell size unknown ({e})", file=sys.stderr)
            if unit is None:
                results[name] = {"missing": "cell size unknown (bench_quality cell-size)"}
                continue
        work = os.path.join(workroot, name)
        rows = b.case(name, src, iso, field, unit, work)
        rows["_info"] = {"input": src, "iso": iso, "field": field, "unit": unit}
        results[name] = rows
        if name == a.svg_case:
            w, s = b.svgs(name, work, outdir)
            svg_written += w
            svg_notes += s
        if not a.keep_meshes and name != a.svg_case:
            shutil.rmtree(work, ignore_errors=True)
        fails = [k for k, r in rows.items() if k != "_info" and r.get("status") != "ok"]
        print(f"run.py: {name} (iso {iso}{', ' + field if field else ''}, unit {unit:.6g}) done in "
              f"{time.time() - t0:.1f} s" + (f"; failed: {', '.join(fails)}" if fails else ""), file=sys.stderr)

    print(f"\nSnapMC γ = {GAMMA}; CGAL {CGAL_OPS[0][1]}/{CGAL_OPS[1][1]}/{CGAL_OPS[2][1]} on the "
          f"`{dict(b.methods)[b.cgal_from]}` surface, "
          f"{a.iterations} iterations; snapmc mesh --threads {a.threads}; best of {a.repeat}; distances in grid units "
          f"(volumes: smallest spacing; tet meshes: mean tet edge length); {a.samples_per_triangle:g} samples per "
          "triangle.")
    print_table("Regular volumes", vol_cases, results, b.methods)
    print_table("Tetrahedral meshes", mesh_cases, results, b.methods)
    with open(os.path.join(outdir, "results.json"), "w") as f:
        json.dump({"methods": b.methods, "improve_args": b.improve, "results": results,
                   "options": vars(a)}, f, indent=1)
    print(f"\nresults: {os.path.join(outdir, 'results.json')} (total {time.time() - t_start:.0f} s)")
    if a.svg_case in results:
        for s in svg_written:
            print(f"angle histograms: {s}")
        for s in svg_notes:
            print(f"angle histograms not drawn: {s}")
    elif a.svg_case:
        print(f"angle histograms: --svg-case {a.svg_case} was not among the data sets run")
    for m in b.missing_tools:
        print(f"note: {m}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""tools/results.py DIR [-o docs/results.md]: docs/results.md from the JSON that tools/collect_results.sh DIR wrote.

Every figure in the output comes from a file of DIR; the text around the tables says what was run, never a
figure. A step whose files are missing or that failed is listed as such, not left out silently.
"""
import argparse
import glob
import json
import math
import os
import shutil
import sys

PAPER = {"packing": 0.756, "stretch": 0.992, "geometry_db": 84.6, "normal_db": 30.8}
DISPLAY = {"stanford-bunny": "bunny", "rocker-arm": "rocker arm"}


class Results:
    def __init__(self, directory):
        self.dir = directory
        self.missing = []
        self.runs = {}
        for path in sorted(glob.glob(os.path.join(directory, "**", "*.run.json"), recursive=True)):
            name = os.path.relpath(path, directory)[: -len(".run.json")]
            with open(path) as f:
                self.runs[name] = json.load(f)

    def get(self, name):
        """The JSON step `name` printed, or None (noted) when it failed or did not run."""
        run = self.runs.get(name)
        path = os.path.join(self.dir, name + ".json")
        if run is None or run["exit_code"] != 0 or not os.path.exists(path):
            self.missing.append(name)
            return None
        with open(path) as f:
            try:
                return json.load(f)
            except json.JSONDecodeError:
                self.missing.append(name)
                return None

    def text(self, name):
        path = os.path.join(self.dir, name)
        if not os.path.exists(path):
            self.missing.append(name)
            return None
        with open(path) as f:
            return f.read()

    def command(self, name):
        run = self.runs.get(name)
        if run is None:
            return "`(not run)`"
        words = [w.replace(os.path.abspath(self.dir) + "/", "") for w in run["command"]]
        words = ["mcgim" if w.endswith("apps/mcgim/mcgim") else w for w in words
                 if w not in ("--json", "--benchmark_format=json")]
        words = [("build/bench/" + os.path.basename(w)) if "/bench/bench_" in w else w for w in words
                 if w != "gbench_json"]
        return "`" + " ".join(words) + "`"

    def ran(self, name):
        """Whether step `name` ran and exited 0 (else noted)."""
        run = self.runs.get(name)
        if run is None or run["exit_code"] != 0:
            self.missing.append(name)
            return False
        return True


def mesh_name(path):
    base = os.path.splitext(os.path.basename(path))[0]
    return DISPLAY.get(base, base)


def num(x, digits=0):
    if x is None:
        return "—"
    if isinstance(x, float) and math.isinf(x):
        return "∞"
    return f"{x:,.{digits}f}"


def pct(x, digits=2):
    return "—" if x is None else f"{100 * x:.{digits}f}%"


def db(x, digits=2):
    return "∞" if x is None else f"{x:.{digits}f} dB"


def sec(x, digits=2):
    return "—" if x is None else f"{x:.{digits}f} s"


def ms(x, digits=1):
    return "—" if x is None else f"{x:.{digits}f} ms"


def ratio(x, digits=2):
    return "—" if x is None else f"×{x:.{digits}f}"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


STAGE_ORDER = ["chart count", "chartify", "parametrize", "pack", "sample", "zipper", "optimize"]


def stage_list(seconds, digits=2):
    """'chartify 0.87, parametrize 1.15, … s' in the pipeline's order (stages under 0.05 s left out when digits is 1)."""
    names = [k for k in STAGE_ORDER if k in seconds] + sorted(k for k in seconds if k not in STAGE_ORDER)
    shown = [k for k in names if digits > 1 or seconds[k] >= 0.05]
    return ", ".join(f"{k} {seconds[k]:.{digits}f}" for k in shown) + " s" if shown else ""


def stages(report):
    return stage_list(report["build"]["stage_seconds"])


def section_horse(r):
    out = ["## The builder on the horse\n"]
    opt, unopt = r.get("horse"), r.get("horse_unoptimized")
    if not opt or not unopt:
        return out + ["(not measured)\n"]
    b, q, uq = opt["build"], opt["quality"], unopt["quality"]
    rec = b["reconstruction"]
    out.append(
        f"{r.command('horse')}, every other option the default, and the same with `--no-optimize`; the PSNRs "
        "from 1M samples per surface. The time is the build's stages (without loading and the PSNRs).\n"
    )
    out.append(
        table(
            ["", "mcgim", "paper (Table 1)"],
            [
                ["dimensions", f"{b['width']}×{b['height']} = {num(rec['samples'])} samples", "281×228"],
                ["packing efficiency", pct(b["packing_efficiency"]), pct(PAPER["packing"], 1)],
                ["defined / unique samples", f"{num(rec['defined_samples'])} / {num(rec['unique_vertices'])}",
                 "48,389 / 41,857"],
                ["stretch efficiency", f"{pct(b['stretch_efficiency'])} ({pct(b['packed_stretch_efficiency'])} as "
                 "packed)", pct(PAPER["stretch"], 1)],
                ["geometry PSNR, unoptimized / optimized",
                 f"{db(uq['geometry_psnr_db'])} / {db(q['geometry_psnr_db'])}", db(PAPER["geometry_db"], 1)],
                ["normal PSNR, unoptimized / optimized", f"{db(uq['normal_psnr_db'])} / {db(q['normal_psnr_db'])}",
                 db(PAPER["normal_db"], 1)],
                ["shading normal PSNR, unoptimized / optimized",
                 f"{db(uq['shading_normal_psnr_db'])} / {db(q['shading_normal_psnr_db'])}", ""],
                ["watertight", "yes" if opt["watertight"] else "**no**", "yes"],
                ["time", f"{sec(b['seconds'])} ({stages(opt)})", "1–2 hours"],
            ],
        )
    )
    rows = [
        [lv["level"], f"{lv['width']}×{lv['height']}", num(lv["defined_samples"]), num(lv["triangles"]),
         f"{lv['error_rms']:.2e} / {lv['error_max']:.2e}" if lv.get("error_rms") is not None else "—",
         "yes" if lv["watertight"] else "**no**", sec(lv["seconds"])]
        for lv in opt["levels"]
    ]
    out.append(
        "\nIts levels of detail (the default chain), each level's RMS / maximum distance to the source in units "
        "of the source's bounding-box diagonal:\n\n"
    )
    out.append(table(["level", "dimensions", "defined", "triangles", "error RMS / max", "watertight", "time"], rows))
    return out


def section_growth(r):
    out = ["## Chart growth\n"]
    on, off = r.get("horse_unoptimized"), r.get("horse_no_growth")
    opt = r.get("horse")
    rows = []
    if on and opt and off:
        b, boff = opt["build"], off["build"]
        out.append(
            f"Chart growth into the free space of the packing (the default) against {r.command('horse_no_growth')}: "
            "the walk's packing alone.\n\n"
        )
        out.append(
            table(
                ["", "chart growth (default)", "`--no-grow-charts`"],
                [
                    ["packing efficiency", f"{pct(b['packing_efficiency'])} (the walk's: "
                     f"{pct(b['walk_packing_efficiency'])})", pct(boff["packing_efficiency"])],
                    ["charts grown", num(b["grown_charts"]), "0"],
                    ["defined / unique samples",
                     f"{num(b['reconstruction']['defined_samples'])} / {num(b['reconstruction']['unique_vertices'])}",
                     f"{num(boff['reconstruction']['defined_samples'])} / "
                     f"{num(boff['reconstruction']['unique_vertices'])}"],
                    ["stretch efficiency as packed", pct(b["packed_stretch_efficiency"]),
                     pct(boff["packed_stretch_efficiency"])],
                    ["geometry PSNR, optimized", db(opt["quality"]["geometry_psnr_db"]),
                     db(off["quality"]["geometry_psnr_db"])],
                ],
            )
        )
    for loss, name in [("0.001", "horse_grow_loss_0.001"), ("0.0015 (default)", "horse_unoptimized"),
                       ("0.002", "horse_grow_loss_0.002")]:
        d = r.get(name)
        if d:
            rows.append([loss, pct(d["build"]["packing_efficiency"]), db(d["quality"]["geometry_psnr_db"]),
                         pct(d["build"]["packed_stretch_efficiency"])])
    if rows:
        out.append(
            "\nThe stretch chart growth may give up, unoptimized (`mcgim build assets/horse.ply -o horse.exr "
            "--no-optimize --grow-stretch-loss F`):\n\n"
        )
        out.append(table(["`--grow-stretch-loss`", "packing efficiency", "geometry PSNR", "stretch as packed"],
                         rows))
    return out


def section_table1(r):
    out = ["## The paper's Table 1, and its settings on the other assets\n"]
    md = r.text("table1.md") if r.ran("table1") else None
    if md is None:
        return out + ["(not measured)\n"]
    out.append(
        f"{r.command('table1')} (this table is its output): 25 charts requested, the default options, 1M samples "
        "per surface for each PSNR, one run. Equal memory: the budget of the paper's 257×257 geometry image, "
        "66,049 samples; equal rendering: the largest budget found whose MCGIM has at most 66,049 defined samples "
        "(so it picks its own budget; more charts than requested are splits). The time is the whole build. The "
        "paper's row is its Table 1 MCGIM of the horse. Woody is made of axis-aligned planes: its normals are "
        "exact (∞).\n\n"
    )
    lines = md.strip().splitlines()
    start = next((i for i, l in enumerate(lines) if l.startswith("|")), 0)
    out.append("\n".join(lines[start:]) + "\n")
    return out


def section_seeds(r):
    out = ["## Seeds\n"]
    d = r.get("horse_seeds")
    if not d:
        return out + ["(not measured)\n"]
    b = d["build"]
    tries = b["seed_tries"]
    mean = sum(t["packing_efficiency"] for t in tries) / len(tries)
    out.append(
        f"{r.command('horse_seeds')} chartifies, parametrizes and packs seeds 1–{len(tries)} and builds the one "
        "whose packing holds the most samples (its atlas and packing are kept, not made again):\n\n"
    )
    out.append(table(["seed"] + [str(t["seed"]) for t in tries] + ["mean"],
                     [["packing efficiency"] + [pct(t["packing_efficiency"]) for t in tries] + [pct(mean)]]))
    out.append(
        f"\nBuilt: seed {b['seed']}, {b['width']}×{b['height']}, {pct(b['packing_efficiency'])}, "
        f"{num(b['reconstruction']['defined_samples'])} defined samples, geometry PSNR "
        f"{db(d['quality']['geometry_psnr_db'])}, normal PSNR {db(d['quality']['normal_psnr_db'])}, "
        f"{'watertight' if d['watertight'] else '**not watertight**'}, {sec(b['seconds'])} of stages.\n"
    )
    return out


def section_builder(r):
    out = ["## Builder growth\n"]
    d = r.get("builder")
    if not d:
        return out + ["(not measured)\n"]
    out.append(
        f"{r.command('builder')}: 25 charts, optimized, one level; the horse at each budget, then subdivided "
        "(1-to-4) at the middle budget; peak memory is the process's resident peak during that build.\n\n"
    )
    rows = []
    for row in d["rows"]:
        st = row.get("stage_seconds") or {}
        rows.append([
            f"{num(row['faces'])}" + (f" ({row['subdivisions']}× subdivided)" if row["subdivisions"] else ""),
            num(row["budget"]), "all" if row["threads"] is None else row["threads"],
            sec(row["total_seconds"]) if row["ok"] else f"failed: {row['error']}",
            num(row["peak_mib"]) + " MiB" if row["peak_mib"] is not None else "—",
            stage_list(st, 1),
        ])
    out.append(table(["faces", "budget", "threads", "time", "peak memory", "stages"], rows))
    if d.get("growth"):
        out.append("\nGrowth in the faces at the middle budget (time ∝ faces^exponent; n log n's exponent beside):\n\n")
        out.append(table(["faces", "time ratio", "exponent", "n log n"],
                         [[f"{num(g['from_faces'])} → {num(g['to_faces'])}", f"{g['time_ratio']:.2f}",
                           f"{g['exponent']:.2f}", f"{g['n_log_n_exponent']:.2f}"] for g in d["growth"]]))
    sp = d.get("speedup")
    if sp:
        out.append(
            f"\nThreads (oneTBB): the {num(sp['budget'])}-sample build on 1 thread {sec(sp['one_thread_seconds'])}, "
            f"on {sp['threads']} {sec(sp['threads_seconds'])}: {ratio(sp['speedup'])}"
            f"{', the same defined samples' if sp['identical_defined'] else ', **different samples**'}.\n"
        )
    t1, t2 = r.get("horse_threads_1"), r.get("horse_threads_2")
    if t1 and t2:
        out.append(
            f"\n{r.command('horse_threads_1')}: {sec(t1['build']['seconds'])} of stages; `--threads 2`: "
            f"{sec(t2['build']['seconds'])} ({ratio(t1['build']['seconds'] / t2['build']['seconds'])}).\n"
        )
    return out


def section_charts(r):
    out = ["## Chart count for the budget\n"]
    d = r.get("charts")
    if not d:
        return out + ["(not measured)\n"]
    out.append(
        f"{r.command('charts')}: one level, §4.6 on, geometry PSNR of level 0 from 1M samples per surface; "
        "every fixed count beside `--charts auto` (a hill climb from 25 over 5, 10, 25, 50, 100; its time is the "
        "counts tried and the build kept):\n\n"
    )
    counts = sorted({f["charts"] for row in d["rows"] for f in row["fixed"]})
    rows = []
    for row in d["rows"]:
        by = {f["charts"]: f for f in row["fixed"]}
        cells = [f"{by[c]['geometry_psnr_db']:.2f}" if c in by and by[c]["error"] is None else "fails"
                 for c in counts]
        a = row["auto"]
        tried = ", ".join(str(t["charts"]) for t in row["auto_tries"])
        rows.append([mesh_name(row["mesh"]), num(row["budget"])] + cells + [
            f"{a['charts']}, {a['geometry_psnr_db']:.2f}" if a.get("error") is None else "fails", tried,
            f"{row['auto_minus_best_db']:+.2f}", f"{row['auto_minus_default_db']:+.2f}",
            ratio(row["auto_per_default_seconds"])])
    out.append(table(["mesh", "budget"] + [str(c) for c in counts] +
                     ["auto: count, dB", "counts tried", "auto − best", "auto − 25", "auto time / 25's"], rows))
    return out


def section_optimize(r):
    out = ["## Geometry image optimization\n"]
    on, off = r.get("fandisk"), r.get("fandisk_unoptimized")
    if not on or not off:
        return out + ["(not measured)\n"]
    out.append(
        f"{r.command('fandisk')}, and the same with `--no-optimize` (the README's pictures: `mcgim render FILE "
        f"--view 120,20 --zoom 3`): geometry PSNR {db(off['quality']['geometry_psnr_db'])} unoptimized, "
        f"{db(on['quality']['geometry_psnr_db'])} optimized; normal PSNR {db(off['quality']['normal_psnr_db'])} "
        f"and {db(on['quality']['normal_psnr_db'])}; §4.6 took {sec(on['build']['stage_seconds']['optimize'])}.\n"
    )
    return out


def section_lod(r):
    out = []
    d = r.get("lod")
    if not d:
        return ["## Levels of detail\n", "(not measured)\n"]
    out.append("## Levels of detail\n")
    out.append(
        f"{r.command('lod')}: every level's geometry and normal PSNR against the source from "
        f"{num(d['samples'])} samples per surface, beside meshoptimizer's `meshopt_simplify` with the target set "
        "to the level's triangle count and no error bound, measured by the same metrics (Δ: the level's geometry "
        "PSNR minus the simplifier's; where the level has more triangles than the source, the source itself).\n\n"
    )
    rows = []
    for lv in d["levels"]:
        simp = (f"the source ({num(lv['meshopt_triangles'])})" if lv["meshopt_geometry_psnr_db"] is None else
                f"{num(lv['meshopt_triangles'])}: {lv['meshopt_geometry_psnr_db']:.2f} / "
                f"{lv['meshopt_normal_psnr_db']:.2f} dB")
        delta = lv["geometry_psnr_delta_db"]
        rows.append([mesh_name(lv["mesh"]), lv["level"], f"{lv['width']}×{lv['height']}",
                     num(lv["defined_samples"]), num(lv["triangles"]),
                     f"{lv['geometry_psnr_db']:.2f} / {lv['normal_psnr_db']:.2f} dB", simp,
                     "—" if delta is None else f"{delta:+.2f}"])
    out.append(table(["mesh", "level", "dimensions", "defined", "triangles", "geometry / normal PSNR",
                      "simplifier: triangles, geometry / normal PSNR", "Δ geometry"], rows))
    out.append("\nBuild time of the chain against one level (`--levels 1`), in the same run:\n\n")
    out.append(table(
        ["mesh", "levels", "chain", "one level", "chain / one level", "with `--level-tries 1`", "chain end"],
        [[mesh_name(c["mesh"]), c["levels"], sec(c["chain_seconds"], 1), sec(c["one_level_seconds"], 1),
          ratio(c["chain_per_one_level"]),
          f"{sec(c['fast_chain_seconds'], 1)} ({ratio(c['fast_chain_per_one_level'])}, {c['fast_chain_levels']} levels)",
          c["chain_end"]] for c in d["chains"]]))
    out.append("\n## Normal maps\n\n")
    out.append(
        f"`mcgim bench lod` (normal map scale {d['normal_map_scale']}, {d['image_size']}×{d['image_size']} "
        "images): the level `--lod auto` picks at that size (1 pixel) against the source mesh drawn with its own "
        "normals from the same camera, image PSNR over the model's pixels:\n\n"
    )
    out.append(table(["mesh (level)", "shaded with the §3 normals", "shaded with the level's normal map"],
                     [[f"{mesh_name(c['mesh'])} (level {c['normal_map_level']})", db(c["shaded_image_psnr_db"]),
                       db(c["normal_mapped_image_psnr_db"])] for c in d["chains"]]))
    s = d.get("scene")
    out.append("\n## LOD scene\n\n")
    if s:
        per = " / ".join(str(n) for n in s["instances_per_level"])
        out.append(
            f"`mcgim bench lod`: {s['instances']} {mesh_name(s['mesh'])}s on a {d['scene_side']}×{d['scene_side']} "
            f"grid receding from the camera, {s['width']}×{s['height']} on {s['device']}, each drawn with the level "
            f"its bounding sphere's distance allows at {d['pixel_error']:g} pixel ({per} instances at levels "
            f"0–{len(s['instances_per_level']) - 1}, {num(s['lod_triangles'])} triangles) against level 0 "
            f"everywhere ({num(s['finest_triangles'])} triangles): median frame {ms(s['lod_ms'])} against "
            f"{ms(s['finest_ms'])}, {ratio(s['finest_per_lod'])}.\n"
        )
    return out


def section_scene(r):
    out = ["## Scenes and GPU culling\n"]
    runs = [(n, r.get(n)) for n in ("scene_level0", "scene_auto")]
    runs = [(n, d) for n, d in runs if d]
    if not runs:
        return out + ["(not measured)\n"]
    d0 = runs[0][1]
    out.append(
        f"{r.command(runs[0][0])} ({d0['grid']} grid of the horse MCGIM, {d0['width']}×{d0['height']}, median of "
        f"{d0['frames']} frames on {d0['device']}), and the same with `--lod auto` (each instance at the coarsest "
        "level within 1 pixel). Culled (\"on\": frustum, facing away, back faces), culled with occlusion against "
        "the frame before's depth (\"occl\") and unculled (\"off\") in the same run. \"inside\": the eye at the "
        "grid's centre at the models' mid height, most of them behind or beside it; \"outside\": the whole grid "
        "framed; \"above\": nothing on screen (the frame's fixed cost). The last column: pixels that differ from "
        "the unculled image.\n\n"
    )
    rows = []
    for name, d in runs:
        comp = {(c["view"], c["cull"]): c for c in d["comparisons"]}
        for row in d["rows"]:
            c = comp.get((row["view"], row["cull"]))
            rows.append([row["view"], d["lod"], row["cull"], f"{num(row['tiles_drawn'])} of {num(row['tiles'])}",
                         f"{num(row['triangles_drawn'])} of {num(row['triangles'])}", num(row["draws"]),
                         ms(row["frame_ms"]), ratio(c["unculled_per_culled"]) if c else "",
                         num(c["differing_pixels"]) if c else ""])
    out.append(table(["view", "level", "culling", "tiles drawn", "triangles drawn", "draws", "frame",
                      "unculled / this", "differing pixels"], rows))
    return out


def section_compress(r):
    out = ["## Compact files against Draco\n"]
    d = r.get("compress")
    if not d:
        return out + ["(not measured)\n"]
    out.append(
        f"{r.command('compress')}: every mesh built at {num(min(d['budgets']))} to {num(max(d['budgets']))} samples "
        f"and encoded at {min(d['bits'])} to {max(d['bits'])} bits, beside Draco (`draco_encoder -cl 10 -qp "
        f"{min(d['qp'])}..{max(d['qp'])} --skip NORMAL` on the source mesh, decoded by `draco_decoder`), all "
        "measured with the metrics of `mcgim compare`; Draco's decoder timed in `mcgim-draco-decode`. Bytes each "
        "needs for a geometry PSNR against the source (Draco interpolated log-linearly between its `-qp` settings; "
        "`.mcz` the smallest file at or above the target that keeps the topology): `.mcz` / Draco bytes (their "
        "ratio), and the `.mcz`'s decode speed over Draco's:\n\n"
    )
    targets = d["targets_psnr_db"]
    meshes = list(dict.fromkeys(e["mesh"] for e in d["equal_psnr"]))
    rows = []
    for m in meshes:
        cells = []
        for t in targets:
            e = next((e for e in d["equal_psnr"] if e["mesh"] == m and e["target_psnr_db"] == t), None)
            if e is None or e["mcz_bytes"] is None or e["draco_bytes"] is None:
                cells.append("not reached")
            else:
                cells.append(f"{num(e['mcz_bytes'])} / {num(e['draco_bytes'])} B ({e['mcz_per_draco']:.2f}, "
                             f"{ratio(e['decode_speedup'], 1)})")
        rows.append([mesh_name(m)] + cells)
    out.append(table(["mesh"] + [f"{t:g} dB" for t in targets], rows))
    if d.get("failed_builds"):
        out.append("\nBuilds that failed: " + "; ".join(
            f"{mesh_name(f['mesh'])} at {num(f['budget'])}: {f['error']}" for f in d["failed_builds"]) + ".\n")
    if d.get("png_file"):
        out.append("\n![.mcz against Draco](compress.png)\n")
    info, comp = r.get("info_horse_mcz"), r.get("compare_horse_mcz")
    if info and comp and info.get("quantization"):
        out.append(
            f"\n`mcgim encode horse.exr -o horse.mcz` (the default bits) on the horse MCGIM above, its "
            f"{len(info['levels'])} levels: {info['quantization']['bits']} bits, {num(info['file_size_bytes'])} B, "
            f"geometry PSNR of level 0 {db(comp['geometry_psnr_db'])}.\n"
        )
    return out


def section_engine(r):
    out = ["## Engine\n"]
    d = r.get("engine")
    if not d:
        return out + ["(not measured)\n"]
    sizes = [row["size"] for row in d["rows"]]
    out.append(
        f"{r.command('engine')} on {d['device']} ({d['clock']}; the minimum of {d['repetitions']} runs, frames of "
        f"{d['frame_size']}²), for N×N MCGIMs:\n\n"
    )
    out.append(table(
        ["figure"] + [f"{s}²" for s in sizes] + ["goal (for a GPU)"],
        [["expansion / plain copy of its bytes"] + [f"{row['expand_per_copy']:.2f}" for row in d["rows"]] +
         [f"{d['expand_per_copy_goal']:g}"],
         ["compacted MCGIM draw / ordinary indexed mesh"] +
         [f"{row['compacted_per_ordinary']:.2f}" if row["compacted_per_ordinary"] is not None else "—"
          for row in d["rows"]] + [f"{d['draw_per_ordinary_goal']:g}"],
         ["expansion"] + [ms(row["expand_ms"], 2) for row in d["rows"]] + [""],
         ["draw, compacted MCGIM"] + [ms(row["draw_compacted_ms"]) for row in d["rows"]] + [""],
         ["draw, ordinary indexed mesh"] + [ms(row["draw_ordinary_ms"]) for row in d["rows"]] + [""],
         ["triangles"] + [num(row["triangles"]) for row in d["rows"]] + [""]]))
    return out


def section_texture(r):
    out = ["## Texture mapping\n"]
    rows = []
    for path in sorted(glob.glob(os.path.join(r.dir, "regularize_*_0.run.json"))):
        name = os.path.basename(path)[len("regularize_"): -len("_0.run.json")]
        a, b = r.get(f"regularize_{name}_0"), r.get(f"regularize_{name}_10")
        if a and b:
            rows.append([DISPLAY.get(name, name), db(a["quality"]["geometry_psnr_db"]),
                         db(b["quality"]["geometry_psnr_db"]),
                         "yes" if a["watertight"] and b["watertight"] else "**no**"])
    if not rows:
        return out + ["(not measured)\n"]
    out.append(
        "`--regularize 10` evens the quads at the chart seams for texture mapping, at a small cost in geometry. "
        "Geometry PSNR at the default budget, one level (`mcgim build MESH -o OUT.exr --levels 1`, and the same "
        "with `--regularize 10`):\n\n"
    )
    out.append(table(["mesh", "without", "`--regularize 10`", "watertight"], rows))
    out.append(
        "\nThe texture renders (spot, four views, the MCGIM against the source mesh with its own UVs) are "
        "measured by `build/tests/test_texture --gtest_filter='TextureRender.*'`, which prints its image PSNRs.\n"
    )
    return out


def section_metrics(r):
    out = ["## Metrics\n"]
    a, b = r.get("compare_horse_mcgim"), r.get("compare_horse_draco11")
    if not a and not b:
        return out + ["(not measured)\n"]
    out.append("The examples of the README's definitions, measured with `mcgim compare REFERENCE APPROX` "
               "(1M samples per surface):\n\n")
    if a:
        out.append(
            f"- the horse's MCGIM above ({r.command('compare_horse_mcgim')}): geometry PSNR "
            f"{db(a['geometry_psnr_db'])}, normal PSNR {db(a['normal_psnr_db'])} (the paper's definition), "
            f"shading normal PSNR {db(a['shading_normal_psnr_db'])};\n"
        )
    if b:
        out.append(
            "- orientation per component: the horse against its Draco round trip at `-qp 11` (`draco_encoder -cl 10 "
            "-qp 11 --skip NORMAL`, then `draco_decoder`), whose tiny holes keep the loader from turning it "
            f"outward: geometry {db(b['geometry_psnr_db'])}, normals {db(b['normal_psnr_db'])}, "
            f"{b['flipped_components']} of {b['components']} components of the copy flipped to agree.\n"
        )
    return out


def section_budgets(r):
    out = ["## High budgets and the normal PSNR\n"]
    rows = []
    for name, budget in (("horse", 65536), ("horse_budget_262144", 262144), ("horse_budget_1048576", 1048576),
                         ("horse_budget_4194304", 4194304)):
        d = r.get(name)
        if not d:
            continue
        b, q = d["build"], d["quality"]
        rows.append([f"MCGIM, budget {num(budget)}",
                     f"{b['width']}×{b['height']}, {num(b['reconstruction']['defined_samples'])} defined",
                     db(q["geometry_psnr_db"]), db(q["normal_psnr_db"]), db(q["shading_normal_psnr_db"]),
                     f"{sec(b['seconds'], 1)} ({stages(d)})"])
    builder = r.get("builder")  # its rows give the horse's faces subdivided 0, 1 and 2 times
    faces = {row["subdivisions"]: row["faces"] for row in builder["rows"]} if builder else {}
    for times in (1, 2):
        d = r.get(f"compare_horse_flat_{times}")
        if d:
            size = f"{num(faces[times])} faces" if times in faces else ""
            rows.append([f"the horse subdivided 1-to-4 flat, {times}×", size,
                         db(d["geometry_psnr_db"]), db(d["normal_psnr_db"]), db(d["shading_normal_psnr_db"]), ""])
    if not rows:
        return out + ["(not measured)\n"]
    out.append(
        f"The horse ({num(faces[0]) if 0 in faces else '—'} faces) built at higher budgets (`mcgim build assets/horse.ply -o OUT.exr --budget B "
        "--levels 1`), and the horse itself subdivided flat (`tools/subdivide_flat.py`: the same surface with more "
        "faces), against the horse (`mcgim compare`). Once the samples lie on the source's flat facets their "
        "normals are the facets', and the normal PSNR, which compares with the interpolated vertex normals, "
        "tends to the subdivided horse's figure (README, Definitions):\n\n"
    )
    out.append(table(["approximation", "size", "geometry PSNR", "normal PSNR", "shading normal PSNR",
                      "build time (stages)"], rows))
    return out


def gbench_rows(d):
    rows = []
    skip = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads", "iterations",
            "real_time", "cpu_time", "time_unit", "family_index", "per_family_instance_index", "aggregate_name",
            "aggregate_unit", "label", "error_occurred", "error_message"}
    for b in d.get("benchmarks", []):
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        unit = b.get("time_unit", "ns")
        scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[unit]
        counters = ", ".join(f"{k} {v:.4g}" for k, v in b.items() if k not in skip and isinstance(v, (int, float)))
        rows.append([f"`{b['name']}`", ms(b["real_time"] * scale, 2), ms(b["cpu_time"] * scale, 2), counters])
    return rows


def section_gbench(r):
    out = ["## Google Benchmark targets\n"]
    out.append("`./run.sh bench` runs every target of `bench/`; here each once (wall and CPU time per iteration; "
               "the counters are each benchmark's own figures):\n")
    for name in sorted(n for n in r.runs if n.startswith("gbench/")):
        d = r.get(name)
        out.append(f"\n### {os.path.basename(name)}\n\n")
        if not d:
            out.append("(failed: see its log)\n")
            continue
        out.append(table(["benchmark", "wall", "CPU", "counters"], gbench_rows(d)))
    return out


def header(r):
    commits = sorted({run["commit"] for run in r.runs.values()})
    dates = sorted({run["date"] for run in r.runs.values()})
    with open(os.path.join(r.dir, "machine.json")) as f:
        m = json.load(f)
    return [
        "# mcgim — measured figures\n",
        f"Measured at commit {', '.join(commits)} on {' to '.join(dict.fromkeys([dates[0], dates[-1]]))}, on one "
        f"machine: {m['cores']} cores ({m['cpu']}), {m['memory_gib']} GiB of memory, no GPU; Vulkan on Mesa lavapipe "
        "(the CPU Vulkan driver). Each figure is one run of the command shown with it, whose time can vary by tens "
        "of percent on a shared machine.\n",
        "Generated: `./run.sh results` runs every command (`tools/collect_results.sh`) and writes this file from "
        "their JSON (`tools/results.py`); nothing in it is typed by hand. `mcgim` is `build/apps/mcgim/mcgim`. The "
        "metrics are those of the README's [Definitions](../README.md#definitions).\n",
    ]


README_BEGIN = "<!-- results: generated by ./run.sh results (tools/results.py) -->\n"
README_END = "<!-- results end -->\n"


def readme_table(r):
    """The README's results table: the horse beside the paper's Table 1."""
    opt = r.get("horse")
    if not opt:
        return None
    b, q = opt["build"], opt["quality"]
    return (
        "The horse (`assets/horse.ply`) at the default budget of 65,536 samples and 25 charts "
        f"({r.command('horse')}), on the machine of [docs/results.md](docs/results.md), beside the paper's "
        "Table 1:\n\n" + table(
            ["", "mcgim", "paper (Table 1)"],
            [["packing efficiency", pct(b["packing_efficiency"]), pct(PAPER["packing"], 1)],
             ["stretch efficiency", f"{pct(b['stretch_efficiency'])} ({pct(b['packed_stretch_efficiency'])} as packed)",
              pct(PAPER["stretch"], 1)],
             ["geometry PSNR, optimized", db(q["geometry_psnr_db"]), db(PAPER["geometry_db"], 1)],
             ["normal PSNR, optimized", db(q["normal_psnr_db"]), db(PAPER["normal_db"], 1)],
             ["watertight", "yes" if opt["watertight"] else "**no**", "yes"],
             ["build time", f"{sec(b['seconds'])} of stages", "1–2 hours"]]) + "\n"
    )


def blank_lines(text):
    """A blank line after each heading and around each table, none doubled."""
    out = []
    for line in text.split("\n"):
        prev = out[-1] if out else ""
        is_table = line.startswith("|")
        if prev and ((prev.startswith("#") and line) or (is_table != prev.startswith("|") and line)):
            out.append("")
        out.append(line)
    return "\n".join(out).replace("\n\n\n", "\n\n")


def write_atomically(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def update_readme(r, path):
    with open(path) as f:
        text = f.read()
    if README_BEGIN not in text or README_END not in text:
        sys.exit(f"results.py: {path}: no results markers")
    body = readme_table(r)
    if body is None:
        print(f"results.py: {path}: the horse was not measured, its table left as it is", file=sys.stderr)
        return
    i = text.index(README_BEGIN) + len(README_BEGIN)
    j = text.index(README_END)
    write_atomically(path, text[:i] + body + text[j:])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir")
    p.add_argument("-o", "--output", default="-")
    p.add_argument("--readme", help="also rewrite the results table of this README (between its markers)")
    a = p.parse_args()
    r = Results(a.dir)
    if not r.runs:
        sys.exit(f"results.py: {a.dir}: no *.run.json (run tools/collect_results.sh {a.dir} first)")
    sections = [section_horse, section_table1, section_growth, section_seeds, section_builder, section_charts,
                section_optimize, section_lod, section_scene, section_compress, section_engine, section_texture,
                section_metrics, section_budgets, section_gbench]
    body = []
    for s in sections:
        body += ["\n"] + s(r)
    titles = [l.strip("# \n") for l in "".join(body).splitlines() if l.startswith("## ")]
    anchor = lambda t: "".join(c for c in t.lower().replace(" ", "-") if c.isalnum() or c in "-")
    contents = ["\n## Contents\n\n"] + [f"- [{t}](#{anchor(t)})\n" for t in titles]
    text = "\n".join(header(r)) + "".join(contents) + "".join(body)
    text = blank_lines(text)
    if r.missing:
        text += "\n## Not measured\n\nThese steps failed or did not run: " + ", ".join(
            f"`{n}`" for n in dict.fromkeys(r.missing)) + ".\n"
    if a.output == "-":
        sys.stdout.write(text)
    else:
        write_atomically(a.output, text)
        png = os.path.join(a.dir, "bench-compress", "compress.png")
        if os.path.exists(png):  # the picture the compression section shows, beside the file
            shutil.copyfile(png, os.path.join(os.path.dirname(os.path.abspath(a.output)), "compress.png"))
    if a.readme:
        update_readme(r, a.readme)
    if r.missing:
        print(f"results.py: not measured: {', '.join(dict.fromkeys(r.missing))}", file=sys.stderr)


if __name__ == "__main__":
    main()

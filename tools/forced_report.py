"""The report of the forced-vibration study (gleb_study forced, docs/forced.md): DIR/report.md,
DIR/report.json and PNGs.

Per run (a layer with rolling resistance on the clamped beam, its supports driven by a stepped
sine of acceleration amplitude A through the layer's free-vibration frequency, up and down):
- every dwell's steady amplitude and phase lag of the mean beam displacement at the drive
  frequency (build/tools/gleb_sweep: lock-in over whole periods, steady = 3 successive periods
  agreeing in complex amplitude to TOLERANCE; a dwell that never settles is marked), the
  first dwell (the layer landing while the drive ramps up) left out;
- the resonance: the peak of the up sweep and of the down sweep (a parabola through the
  largest amplitude and its two neighbours), the peak's amplitude per unit drive (m per m/s^2),
  beside the layer's free-vibration frequency (the paper study's damped-sine fit,
  docs/study/report.json), the mass-loaded beam f0/sqrt(1+mu) and the equivalent composite
  beam's frequency (the paper study's bending fit, ks = inf);
- whether the layer left the beam: the fewest disk-beam contacts in a recorded state after the
  first dwell against the most, and the first lift-off time;
- the force chains at the top and the bottom of a cycle (the supports' acceleration up / down,
  the last period of the up sweep's dwell nearest the free frequency) at the largest amplitude.
"""
import json
import math
import os
import subprocess

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import study_report  # noqa: E402 - the paper study's chains grid and helpers

TOLERANCE = 1e-2  # steady: a granular layer's response rattles by ~1e-3 of its amplitude
PEAK_CONTRAST = 1.1  # a resonance peak stands out of both ends of the sweep by this factor


def _sweep_tool():
    here = os.path.dirname(os.path.abspath(__file__))
    for c in (os.environ.get("GLEB_SWEEP"), os.path.join(here, "..", "build", "tools",
                                                           "gleb_sweep")):
        if c and os.access(c, os.X_OK):
            return c
    raise RuntimeError("cannot find build/tools/gleb_sweep: build gleb or set GLEB_SWEEP")


def paper_numbers(src, n):
    """(f_free, f_mass_loaded, f_ecb, mu) of the n-disk layer with rolling resistance from the
    committed paper study, None where it has none."""
    try:
        with open(os.path.join(src, "docs", "study", "report.json")) as f:
            runs = {r["name"]: r for r in json.load(f)["runs"]}
    except (OSError, ValueError, KeyError):
        return None, None, None, None
    fr, br = runs.get(f"free_{n}_roll", {}), runs.get(f"bending_{n}_roll", {})
    ecb = (br.get("ecb") or {}).get("inf", {})
    return fr.get("f_fit"), fr.get("f_mass_loaded"), ecb.get("f_ecb"), fr.get("mu")


def _peak(f, a):
    """Frequency and height of the largest amplitude, refined by a parabola through it and its
    neighbours (in a monotone sweep, so neighbours in the list are neighbours in frequency)."""
    k = int(np.argmax(a))
    if 0 < k < len(a) - 1:
        x, y = np.asarray(f[k - 1:k + 2], float), np.asarray(a[k - 1:k + 2], float)
        c = np.polyfit(x, y, 2)
        if c[0] < 0:
            xv = -c[1] / (2 * c[0])
            if x[0] <= xv <= x[2]:
                return float(xv), float(np.polyval(c, xv))
    return float(f[k]), float(a[k])


def analyse(run, path, out, src):
    res = {"name": run.name, "kind": "forced", "disks": run.disks, "level": run.level,
           "amplitude": run.amplitude, "periods": run.periods, "status": run.status,
           "message": run.message, "sim_s": run.duration, "wall_s": run.wall}
    f_free, f_ml, f_ecb, mu = paper_numbers(src, run.disks)
    res.update(f_free=f_free or run.f_free, f_mass_loaded=f_ml, f_ecb=f_ecb, mu=mu)
    if run.status not in ("done", "skipped") or not os.path.exists(path):
        return res
    res["file_mb"] = os.path.getsize(path) / 1e6
    js = os.path.join(out, "runs", run.name + ".sweep.json")
    p = subprocess.run([_sweep_tool(), path, "--signal", "mean", "--tolerance", str(TOLERANCE),
                        "--json", js], capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        raise RuntimeError(f"gleb_sweep failed: {p.stderr.strip()}")
    with open(js) as f:
        rows = json.load(f)["rows"]
    if len(rows) != len(run.freqs):
        raise RuntimeError(f"gleb_sweep gave {len(rows)} dwells of {len(run.freqs)}")
    m = (len(rows) - 1) // 2  # rows: the landing dwell, the up sweep, the down sweep
    up, down = rows[1:1 + m], rows[1 + m:]
    res["up"] = [[r["frequency"], r["amplitude"], r["phase_lag"], r["steady"]] for r in up]
    res["down"] = [[r["frequency"], r["amplitude"], r["phase_lag"], r["steady"]] for r in down]
    res["unsteady"] = sum(not r["steady"] for r in up + down)
    for key, part in (("up", up), ("down", down)):
        amps = [r["amplitude"] for r in part]
        fp, ap = _peak([r["frequency"] for r in part], amps)
        # A resonance only where the largest dwell is inside the range and stands out of both
        # ends by PEAK_CONTRAST; else the curve is flat or monotone here (no peak in range).
        k = int(np.argmax(amps))
        res[f"resonant_{key}"] = bool(0 < k < len(amps) - 1 and
                                      amps[k] >= PEAK_CONTRAST * max(amps[0], amps[-1]))
        res[f"peak_{key}"], res[f"peak_{key}_amp"] = fp, ap
        res[f"peak_{key}_per_drive"] = ap / run.amplitude
    import h5py

    with h5py.File(path, "r") as f:
        t = f["dem/time"][...]
        c = f["dem/num_beam_contacts"][...]
        t1 = run.periods / run.freqs[0]  # the landing dwell's end
        sel = t >= t1
        res["contacts_min"] = int(np.min(c[sel])) if sel.any() else None
        res["contacts_max"] = int(np.max(c[sel])) if sel.any() else None
        lo = float(f.attrs.get("first_liftoff_time", -1.0))
        res["first_liftoff_s"] = lo if lo >= 0 else None
        ev_t = f["events/time"][...] if "events/time" in f else np.zeros(0)
        ev_k = f["events/kind"][...] if "events/kind" in f else np.zeros(0)
        res["liftoffs_after_landing"] = int(np.sum((ev_k == 1) & (ev_t >= t1)))
    return res


def figures(res, out, runs_dir, runs):
    pngs = {}
    wide = [r for r in res if r.get("up") and r.get("level") == "wide"]
    if wide:
        fig, axes = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
        for r in sorted(wide, key=lambda r: r["disks"]):
            for key, ls in (("up", "-"), ("down", "--")):
                d = np.asarray([x[:3] for x in r[key]], float)
                line, = axes[0].plot(d[:, 0] / r["f_free"], d[:, 1] / r["amplitude"], ls,
                                     marker="o", ms=3, label=f"{r['disks']} disks {key}")
                axes[1].plot(d[:, 0] / r["f_free"], d[:, 2], ls, marker="o", ms=3,
                             color=line.get_color())
        for ax in axes:
            ax.axvline(1.0, color="k", lw=0.8)
            ax.set_xscale("log")
        axes[0].set_yscale("log")
        axes[0].set_ylabel("mean displacement / drive (m per m/s^2)")
        axes[1].set_ylabel("phase lag (rad)")
        axes[1].set_xlabel("f / f_free (f_free: the layer's free vibration after landing)")
        axes[0].legend(fontsize=7)
        fig.suptitle(f"Wide sweeps at the small drive ({wide[0]['amplitude']:g} m/s^2)",
                     fontsize=10)
        fig.tight_layout()
        pngs["wide"] = study_report._save(fig, os.path.join(out, "forced_wide.png"))
    done = [r for r in res if r.get("up") and r.get("level") != "wide"]
    layers = sorted({r["disks"] for r in done})
    if layers:
        fig, axes = plt.subplots(2, len(layers), figsize=(5 * len(layers), 7), squeeze=False)
        for j, n in enumerate(layers):
            ax, axp = axes[0][j], axes[1][j]
            for r in sorted((r for r in done if r["disks"] == n), key=lambda r: r["amplitude"]):
                ff = r["f_free"]
                for key, ls in (("up", "-"), ("down", "--")):
                    d = np.asarray([x[:3] for x in r[key]], float)
                    lab = f"{r['amplitude']:g} m/s^2 {key}"
                    line, = ax.plot(d[:, 0] / ff, d[:, 1] / r["amplitude"], ls, marker="o",
                                    ms=3, label=lab)
                    axp.plot(d[:, 0] / ff, d[:, 2], ls, marker="o", ms=3,
                             color=line.get_color())
                    bad = [k for k, x in enumerate(r[key]) if not x[3]]
                    if bad:
                        ax.plot(d[bad, 0] / ff, d[bad, 1] / r["amplitude"], "x", color="k")
            r0 = next(r for r in done if r["disks"] == n)
            for v, name in ((r0.get("f_mass_loaded"), "mass-loaded"), (r0.get("f_ecb"), "ECB")):
                if v:
                    ax.axvline(v / r0["f_free"], color="grey", lw=0.8, ls=":")
                    ax.text(v / r0["f_free"], ax.get_ylim()[1] * 0.95, name, fontsize=7,
                            rotation=90, va="top")
            ax.axvline(1.0, color="k", lw=0.8)
            ax.set_yscale("log")
            ax.set_title(f"{n} disks (f_free = {r0['f_free']:.2f} Hz)", fontsize=10)
            ax.set_ylabel("mean displacement / drive (m per m/s^2)")
            ax.legend(fontsize=6)
            axp.set_xlabel("f / f_free")
            axp.set_ylabel("phase lag (rad)")
        fig.suptitle("Resonance curves under support motion (x: not steady within the dwell)",
                     fontsize=10)
        fig.tight_layout()
        pngs["resonance"] = study_report._save(fig, os.path.join(out, "forced_resonance.png"))
        fig, ax = plt.subplots(figsize=(6, 4))
        for n in layers:
            rs = sorted((r for r in done if r["disks"] == n), key=lambda r: r["amplitude"])
            a = [r["amplitude"] for r in rs]
            ax.plot(a, [r["peak_up"] / r["f_free"] for r in rs], "-o", label=f"{n} disks up")
            ax.plot(a, [r["peak_down"] / r["f_free"] for r in rs], "--s", ms=4,
                    label=f"{n} disks down")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("supports' acceleration amplitude (m/s^2)")
        ax.set_ylabel("peak frequency / free-vibration frequency")
        ax.legend(fontsize=7)
        fig.tight_layout()
        pngs["peaks"] = study_report._save(fig, os.path.join(out, "forced_peaks.png"))
    for r in res:
        if r.get("level") == "large" and r.get("up"):
            png = study_report.chains_grid(
                os.path.join(runs_dir, r["name"] + ".h5"),
                os.path.join(out, f"forced_chains_{r['disks']}.png"),
                f"{r['disks']} disks, {r['amplitude']:g} m/s^2: top and bottom of a cycle")
            if png:
                pngs[f"chains_{r['disks']}"] = png
    return pngs


def _f(x, fmt="{:.4g}"):
    return study_report._f(x, fmt)


def write(runs, out, args, wall, interrupted):
    src = os.environ.get("GLEB_SOURCE_DIR") or os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    runs_dir = os.path.join(out, "runs")
    res = []
    for r in runs:
        try:
            res.append(analyse(r, os.path.join(runs_dir, r.name + ".h5"), out, src))
        except Exception as e:  # noqa: BLE001 - a damaged file is named, the report goes on
            res.append({"name": r.name, "kind": "forced", "disks": r.disks, "level": r.level,
                        "amplitude": r.amplitude, "status": "unreadable", "message": str(e),
                        "sim_s": r.duration, "wall_s": r.wall})
    pngs = figures(res, out, runs_dir, runs)
    js = {"study": args.study, "quick": args.quick, "wall_s": wall, "interrupted": interrupted,
          "machine": f"{os.cpu_count()} cores", "tolerance": TOLERANCE, "runs": res,
          "figures": pngs}
    with open(os.path.join(out, "report.json"), "w") as f:
        json.dump(js, f, indent=1, default=float)
    done = [r for r in res if r.get("up") and r.get("level") != "wide"]
    wide = [r for r in res if r.get("up") and r.get("level") == "wide"]
    L = [f"# gleb study `forced`{' (--quick)' if args.quick else ''}: stepped-sine sweeps of "
         "support motion", "",
         f"{len(runs)} runs, {sum(r.status in ('done', 'skipped') for r in runs)} complete; "
         f"this invocation {wall / 60:.1f} min wall on {os.cpu_count()} cores"
         f"{'; INTERRUPTED' if interrupted else ''}. Each run: a layer with rolling resistance "
         "on the clamped beam, the supports' vertical acceleration a stepped sine through the "
         "layer's free-vibration frequency f_free and back (docs/forced.md); response: the "
         "mean beam displacement relative to the supports, its steady amplitude and phase at "
         f"the drive frequency (gleb_sweep, tolerance {TOLERANCE:g}).", ""]
    if done:
        L += ["## The resonance against the drive's amplitude", "",
              "| layer | mu | drive (m/s^2) | f_free (Hz) | f0/sqrt(1+mu) | f_ECB | peak up (Hz) "
              "| peak down (Hz) | peak up / f_free | up - down (Hz) | peak / drive (m per m/s^2) "
              "| not steady | disk-beam contacts min / max | disk lift-off events |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        def pk(r, key):
            return _f(r[f"peak_{key}"]) if r[f"resonant_{key}"] else \
                f"none in range (largest at {_f(r[f'peak_{key}'])})"

        for r in sorted(done, key=lambda r: (r["disks"], r["amplitude"])):
            both = r["resonant_up"] and r["resonant_down"]
            L.append(f"| {r['disks']} | {_f(r.get('mu'), '{:.2f}')} | {r['amplitude']:g} | "
                     f"{_f(r['f_free'])} | {_f(r.get('f_mass_loaded'))} | {_f(r.get('f_ecb'))} "
                     f"| {pk(r, 'up')} | {pk(r, 'down')} | "
                     f"{_f(r['peak_up'] / r['f_free'] if r['resonant_up'] else None, '{:.4f}')} | "
                     f"{_f(r['peak_up'] - r['peak_down'] if both else None, '{:+.3f}')} | "
                     f"{_f(r['peak_up_per_drive'], '{:.3g}')} | {r['unsteady']} of "
                     f"{len(r['up']) + len(r['down'])} | {r['contacts_min']} / "
                     f"{r['contacts_max']} | {r['liftoffs_after_landing']} |")
        L += ["", "### What it says (computed from the table)", ""]
        for n in sorted({r["disks"] for r in done}):
            rs = sorted((r for r in done if r["disks"] == n), key=lambda r: r["amplitude"])
            parts = []
            for r in rs:
                a = f"{r['amplitude']:g} m/s^2"
                if r["resonant_up"]:
                    parts.append(f"at {a} the up sweep peaks at {r['peak_up']:.3f} Hz = "
                                 f"{r['peak_up'] / r['f_free']:.3f} f_free"
                                 + (f" (down: {r['peak_down']:.3f} Hz)" if r["resonant_down"]
                                    else ""))
                else:
                    ph = np.mean([x[2] for x in r["up"]])
                    parts.append(f"at {a} no resonance within {r['up'][0][0] / r['f_free']:.2f}"
                                 f"-{r['up'][-1][0] / r['f_free']:.2f} f_free (response "
                                 f"{min(x[1] for x in r['up']) / r['amplitude']:.3g}-"
                                 f"{max(x[1] for x in r['up']) / r['amplitude']:.3g} m per "
                                 f"m/s^2, mean phase lag {ph:.2f} rad)")
                lost = r["contacts_min"] < 0.5 * r["contacts_max"]
                parts[-1] += (f", the layer {'leaves the beam in part of the cycle' if lost else 'stays on the beam'}"
                              f" (disk-beam contacts {r['contacts_min']}-{r['contacts_max']})")
            L.append(f"- {n} disks: " + "; ".join(parts) + ".")
    if wide:
        L += ["", f"## Wide sweeps at the small drive ({wide[0]['amplitude']:g} m/s^2)", "",
              "| layer | f_free (Hz) | swept (f / f_free) | peak up (Hz) | peak up / f_free | "
              "peak down (Hz) | peak / drive (m per m/s^2) | not steady | contacts min / max |",
              "|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(wide, key=lambda r: r["disks"]):
            L.append(f"| {r['disks']} | {_f(r['f_free'])} | {r['up'][0][0] / r['f_free']:.2f}"
                     f"-{r['up'][-1][0] / r['f_free']:.2f} | "
                     f"{_f(r['peak_up']) if r['resonant_up'] else 'none in range'} | "
                     f"{_f(r['peak_up'] / r['f_free'], '{:.3f}') if r['resonant_up'] else '–'} | "
                     f"{_f(r['peak_down']) if r['resonant_down'] else 'none in range'} | "
                     f"{_f(r['peak_up_per_drive'], '{:.3g}')} | {r['unsteady']} of "
                     f"{len(r['up']) + len(r['down'])} | {r['contacts_min']} / "
                     f"{r['contacts_max']} |")
    L += ["", "## Figures", ""]
    for k, v in pngs.items():
        L += [f"![{k}]({v})", ""]
    L += ["## Runs", "",
          "| run | status | wall (s) | simulated (s) | wall / simulated | per dwell (s wall) "
          "| file (MB) | note |", "|---|---|---|---|---|---|---|---|"]
    for r, run in zip(res, runs):
        w = r.get("wall_s")
        L.append(f"| {r['name']} | {r['status']} | {_f(w, '{:.0f}')} | {_f(r.get('sim_s'))} | "
                 f"{_f(w / r['sim_s'] if w else None, '{:.0f}')} | "
                 f"{_f(w / len(run.freqs) if w else None, '{:.1f}')} | "
                 f"{_f(r.get('file_mb'), '{:.1f}')} | {r.get('message') or ''} |")
    path = os.path.join(out, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
    return path

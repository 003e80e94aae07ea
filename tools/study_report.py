"""The report of a gleb study (tools/gleb_study.py): DIR/report.md, DIR/report.json and PNGs.

Numbers per run (report.json "runs"):
  free vibration: mass ratio mu (layer / beam), f0 (the bare clamped-clamped beam, closed form),
    f1 (peak of the amplitude spectrum of the mean beam displacement over t >= FREE_FROM,
    Hann window, parabolic peak), f0 / sqrt(1 + mu) (the mass-loaded beam) and f1's deviation
    from it, the decay rate and frequency of a damped-sine fit of the same signal (scipy
    curve_fit, standard errors), the highest midspan position (> 0: above the straight beam);
  bending: the midspan deflection relaxed (mean over the last 20 % of the relaxation, before the
    load starts) and under the held load (mean over the last 20 % of the hold), and their
    difference dw, the deflection the equivalent composite beam is fitted to (docs/ecb.md).
"""
import json
import math
import os
import re

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

import plot_run  # noqa: E402 - tools/plot_run.py: scene parsing, chains, spectra


# Free vibration is analysed from FREE_FROM (the layer has landed on the beam: the first few
# ms are the drop) and fitted up to FIT_END, while the ringing is well above the residual
# motion: at 9-13 /s the amplitude is down to 1 % by 0.4-0.5 s, after which the mean beam
# displacement holds only a 1e-9 m residual (on the 159-disk layer: a 87.6 Hz beam mode with
# rolling resistance and slow creep at ~4 Hz without), which the scenes' spectrum_from = 0.5 s
# had picked as "the" frequency. The fit is repeated over the early and late halves of the
# window: the damping of a granular layer depends on the amplitude (friction), and so may the
# frequency. Runs shorter than these (--quick) use the same fractions of their duration.
FREE_FROM, FIT_END, FIT_SPLIT = 0.02, 0.5, 0.2
FREE_DURATION = 2.5  # the paper scenes' free-vibration length, for the --quick scaling


def free_windows(duration):
    """(analysis start, fit end, split) in s for a free-vibration run of this duration."""
    k = min(1.0, duration / FREE_DURATION)
    if k < 1.0:  # a shortened run: the fit needs its whole length
        return 0.2 * duration, duration, 0.6 * duration
    return FREE_FROM, FIT_END, FIT_SPLIT


def _scene(f):
    t = f.attrs.get("scene_text", b"")
    return plot_run.parse_scene(t.decode() if isinstance(t, bytes) else str(t))


def _mean_w(f):
    return f["beam/time"][...], np.mean(f["beam/w"][...], axis=1)


def _midspan(f):
    col, _ = plot_run.midspan_column(f)
    return f["beam/time"][...], f["beam/w"][:, col]


def damped_sine(t, y):
    """(decay rate 1/s, its standard error, frequency Hz, its error) or Nones."""
    fit = damped_sine_fit(t, y)
    if fit is None:
        return None, None, None, None
    p, err = fit
    return float(p[1]), float(err[1]), float(abs(p[2])), float(err[2])


def damped_sine_fit(t, y):
    """The least-squares a exp(-lam (t - t0)) cos(2 pi f (t - t0) + ph) + c: (params
    [a, lam, f, ph, c], their standard errors), or None (no scipy, too few points, no fit)."""
    try:
        from scipy.optimize import curve_fit
    except ImportError:
        return None
    if len(t) < 16:
        return None
    t0 = t[0]
    yy = y - np.mean(y)
    spec = np.abs(np.fft.rfft(yy * np.hanning(len(yy)), 8 * len(yy)))
    fq = np.fft.rfftfreq(8 * len(yy), float(np.median(np.diff(t))))
    f0 = fq[int(np.argmax(spec[1:])) + 1]

    def model(tt, a, lam, fr, ph, c):
        return a * np.exp(-lam * (tt - t0)) * np.cos(2 * np.pi * fr * (tt - t0) + ph) + c

    best = None
    for ph in np.linspace(0, 2 * np.pi, 8, endpoint=False):
        try:
            p, cov = curve_fit(model, t, y, p0=[np.ptp(y) / 2, 5.0, f0, ph, np.mean(y)],
                               maxfev=20000)
        except Exception:  # noqa: BLE001 - a start that does not converge
            continue
        r = float(np.sum((model(t, *p) - y) ** 2))
        if best is None or r < best[0]:
            best = (r, p, cov)
    if best is None:
        return None
    _, p, cov = best
    return p, np.sqrt(np.abs(np.diag(cov)))


KS_LIST = ("1e4", "1e5", "1e6", "inf")  # N/m^2; the paper does not give ks (docs/ecb.md)


def ecb_for(disks, q0, dw):
    """{ks: {E1, ratio, f_ecb, f_ratio} or {error}} from build/tools/gleb_ecb, or None."""
    import subprocess

    exe = os.environ.get("GLEB_ECB") or os.path.join(os.path.dirname(__file__), "..", "build",
                                                     "tools", "gleb_ecb")
    if not (exe and os.access(exe, os.X_OK)) or dw is None or not q0:
        return None
    p = subprocess.run([exe, "--count", str(disks), "--q0", repr(q0), "--deflection", repr(dw),
                        "--ks", *KS_LIST], capture_output=True, text=True, timeout=60)
    res = {}

    def key(k):  # gleb_ecb prints 1e+04: back to KS_LIST's spelling
        return next((x for x in KS_LIST if float(x) == float(k)), k)

    for ln in p.stdout.splitlines():
        m = re.match(r"\s*ks = (\S+)\s+E1 =\s*([-0-9.eE+]+) MPa\s+E1I1/E2I2 =\s*([-0-9.eE+]+)"
                     r"\s+f_ECB =\s*([-0-9.eE+]+) Hz\s+f_ECB/f0 =\s*([-0-9.eE+]+)", ln)
        if m:
            res[key(m.group(1))] = dict(E1=float(m.group(2)) * 1e6, ratio=float(m.group(3)),
                                   f_ecb=float(m.group(4)), f_ratio=float(m.group(5)))
            continue
        m = re.match(r"\s*ks = (\S+)\s+ecb: (.*)", ln)
        if m:
            res[key(m.group(1))] = dict(error=m.group(2))
    return res


def analyse(run, path):
    import h5py

    out = {"name": run.name, "kind": run.kind, "disks": run.disks, "rolling": run.roll,
           "status": run.status, "wall_s": run.wall, "sim_s": run.duration,
           "file_mb": run.size / 1e6 if run.size else None, "message": run.message}
    if run.status not in ("done", "skipped"):
        return out
    with h5py.File(path, "r") as f:
        sc = _scene(f)
        beam = sc.get("beam", {})
        m_beam = plot_run.beam_mass(beam)
        m_layer, _ = plot_run.disk_mass(f, sc, f["dem/radius"][...] if "dem/radius" in f else None)
        mu = m_layer / m_beam
        f0 = plot_run.beam_frequency_closed_form(beam)
        out.update(mu=mu, f0=f0, f_mass_loaded=f0 / math.sqrt(1 + mu))
        t, w = _mean_w(f)
        tm, wm = _midspan(f)
        if run.kind == "free":
            t_from, t_end, t_split = free_windows(float(t[-1]))
            sel = t >= t_from
            spec = _spectrum(t[sel], w[sel])
            out["f1"] = spec[2] if spec else None
            fit = sel & (t <= t_end)
            lam, dlam, fr, dfr = damped_sine(t[fit], w[fit])
            out.update(decay=lam, decay_err=dlam, f_fit=fr, f_fit_err=dfr,
                       fit_window=[t_from, t_end])
            for tag, a, b in (("early", t_from, t_split), ("late", t_split, t_end)):
                part = (t >= a) & (t <= b)
                lam, _, fr, _ = damped_sine(t[part], w[part])
                # A part where the ringing has died out fits noise: kept only near the
                # whole window's frequency.
                if fr is None or out["f_fit"] is None or abs(fr / out["f_fit"] - 1) > 0.1:
                    lam, fr = None, None
                out[f"decay_{tag}"], out[f"f_fit_{tag}"] = lam, fr
            # The frequency the claims use: the fit's (standard error ~0.01 Hz) where it
            # converged, else the spectrum's peak (bins of 0.4 Hz, parabolic refinement).
            out["f_meas"] = out["f_fit"] or out["f1"]
            if out["f_meas"]:
                out["f1_vs_mass_loaded_pct"] = 100 * (out["f_meas"] / out["f_mass_loaded"] - 1)
            out["highest_midspan_m"] = float(np.max(wm[tm > 0]))
            out["peak_amplitude_m"] = float(np.max(spec[1])) if spec else None
        else:
            env = (beam.get("loads") or [{}])[0].get("envelope", [])
            t_load = next((float(a) for a, b in env if float(b) == 0.0 and a > 0), 0.0)
            t_ramp = next((float(a) for a, b in env if float(b) > 0), None)
            q0 = max((float(b) for a, b in env), default=0.0)
            relax = (tm > 0.8 * t_load) & (tm <= t_load)
            held = tm >= tm[-1] - 0.2 * (tm[-1] - (t_ramp or 0))
            w_relax = float(np.mean(wm[relax])) if relax.any() else None
            w_held = float(np.mean(wm[held])) if held.any() else None
            out.update(q0=q0, w_relaxed=w_relax, w_held=w_held,
                       dw=(w_held - w_relax) if w_relax is not None and w_held is not None
                       else None)
            out["ecb"] = ecb_for(run.disks, q0, out["dw"])
    return out


F_MIN = 5.0  # Hz: the peak search starts above creep and drift (the lowest Table-1 f1 ~ 15 Hz)


def _spectrum(t, y):
    """(frequencies, amplitudes, peak) with the peak searched above F_MIN and refined by a
    parabola through its bin and the two beside it (plot_run.spectrum_of searches from the
    first bin, where a drifting signal puts its largest amplitude)."""
    s = plot_run.spectrum_of(t, y)
    if s is None:
        return None
    freq, amp = s[0], s[1]
    idx = np.nonzero(freq >= F_MIN)[0]
    if len(idx) < 3:
        return None
    k = int(idx[np.argmax(amp[idx])])
    peak = float(freq[k])
    if idx[0] < k < len(amp) - 1:
        a, b, c = amp[k - 1], amp[k], amp[k + 1]
        den = a - 2 * b + c
        if den != 0:
            peak = float(freq[k] + 0.5 * (a - c) / den * (freq[1] - freq[0]))
    return freq, amp, peak


# --------------------------------------------------------------------------------------------
# Figures


def _save(fig, path):
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return os.path.basename(path)


def chains_grid(path_h5, png, title):
    """All force-chain snapshots of a run in one grid (paper Fig. 7 / 12)."""
    import h5py

    with h5py.File(path_h5, "r") as f:
        names = plot_run.snapshot_names(f)
        if not names:
            return None
        fmax = plot_run.run_f_max(f)
        sc = _scene(f)
        L = plot_run.beam_length(f, sc)
        cols = 1
        rows = int(math.ceil(len(names) / cols))
        fig, axes = plt.subplots(rows, cols, figsize=(12, 1.1 * rows + 0.6), squeeze=False)
        for ax, name in zip(axes.flat, names):
            g = f["chains"][name]
            dx, dy, dr = (np.asarray(g[k][...], float) for k in ("disk_x", "disk_y", "disk_r"))
            segs, widths, _ = plot_run.chain_lines(g, fmax)
            ax.add_collection(PatchCollection([Circle((x, y), r) for x, y, r in zip(dx, dy, dr)],
                                              facecolor="#e0e0e0", edgecolor="#c0c0c0", lw=0.2))
            if len(segs):
                ax.add_collection(LineCollection(segs, linewidths=0.5 * np.asarray(widths),
                                                 colors="red"))
            ax.set_xlim(-0.01 * L, 1.01 * L)
            ax.set_ylim(float(np.min(dy - dr)) - 1e-3, float(np.max(dy + dr)) + 1e-3)
            ax.set_aspect("equal")
            ax.set_title(f"t = {float(g.attrs.get('time', float('nan'))):.4g} s", fontsize=9)
            ax.tick_params(labelsize=7)
        for ax in list(axes.flat)[len(names):]:
            ax.axis("off")
        fig.suptitle(f"{title}: contacts with F >= F_max/100, F_max = {fmax:.3g} N", fontsize=10)
        fig.tight_layout()
        return _save(fig, png)


def figures(res, out, runs_dir):
    pngs = {}
    by = {r["name"]: r for r in res}
    done = [r for r in res if r.get("mu") is not None]
    bend = [r for r in done if r["kind"] == "bending"]
    free = [r for r in done if r["kind"] == "free"]
    import h5py

    # Fig. 7 / 12: chains of the largest layer's runs.
    for kind, label in (("bending", "fig7"), ("free", "fig12")):
        for roll in (True, False):
            c = sorted((r for r in done if r["kind"] == kind and r["rolling"] == roll),
                       key=lambda r: -r["disks"])
            if c:
                r = c[0]
                png = os.path.join(out, f"{label}_chains_{r['name']}.png")
                name = chains_grid(os.path.join(runs_dir, r["name"] + ".h5"), png,
                                   f"{r['name']} ({'with' if roll else 'without'} rolling "
                                   "resistance)")
                if name:
                    pngs[f"{label}_{'roll' if roll else 'noroll'}"] = name
    # Fig. 11: midspan against time, bending.
    if bend:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for r in sorted(bend, key=lambda r: (r["disks"], not r["rolling"])):
            with h5py.File(os.path.join(runs_dir, r["name"] + ".h5"), "r") as f:
                t, w = _midspan(f)
            ax.plot(t, 1e3 * w, lw=1.2 if r["disks"] == max(b["disks"] for b in bend) else 0.7,
                    ls="-" if r["rolling"] else "--", label=r["name"])
        ax.set_xlabel("t (s)")
        ax.set_ylabel("midspan w (mm, up)")
        ax.set_title("Bending: midspan position (paper Fig. 11); dashed: no rolling resistance")
        ax.legend(fontsize=7, ncol=2)
        ax.grid(alpha=0.3)
        pngs["fig11"] = _save(fig, os.path.join(out, "fig11_midspan.png"))
    # Fig. 13: spectra; f1/f0 against mu.
    if free:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for r in sorted(free, key=lambda r: (r["disks"], not r["rolling"])):
            with h5py.File(os.path.join(runs_dir, r["name"] + ".h5"), "r") as f:
                t, w = _mean_w(f)
                sc = _scene(f)
            t_from = free_windows(float(t[-1]))[0]
            s = _spectrum(t[t >= t_from], w[t >= t_from])
            if s:
                ax.semilogy(s[0], s[1], lw=0.9, ls="-" if r["rolling"] else "--",
                            label=f"mu = {r['mu']:.2f} {'roll' if r['rolling'] else 'no roll'}")
        ax.set_xlim(0, 150)
        ax.set_xlabel("f (Hz)")
        ax.set_ylabel("amplitude of the mean beam displacement (m)")
        ax.set_title("Free vibration spectra (paper Fig. 13)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        pngs["fig13"] = _save(fig, os.path.join(out, "fig13_spectra.png"))
        fig, ax = plt.subplots(figsize=(6, 4.5))
        mus = np.linspace(0, max(40, max(r["mu"] for r in free)), 200)
        ax.plot(mus, 1 / np.sqrt(1 + mus), "k-", label="mass-loaded beam 1/sqrt(1 + mu)")
        for roll, mk in ((True, "o"), (False, "s")):
            rr = [r for r in free if r["rolling"] == roll and r.get("f_meas")]
            ax.plot([r["mu"] for r in rr], [r["f_meas"] / r["f0"] for r in rr], mk, mfc="none",
                    label=f"gleb, {'with' if roll else 'without'} rolling resistance")
        ax.set_xscale("symlog", linthresh=1)
        ax.set_xlabel("mass ratio mu (layer / beam)")
        ax.set_ylabel("f1 / f0")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        pngs["freq_ratio"] = _save(fig, os.path.join(out, "freq_ratio_vs_mu.png"))
    # Fig. 10: the equivalent composite beam of each bending run.
    ecb = [r for r in bend if r.get("ecb")]
    if ecb:
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
        for roll, mk in ((True, "o"), (False, "s")):
            rr = sorted((r for r in ecb if r["rolling"] == roll), key=lambda r: r["mu"])
            for ks, ls in zip(KS_LIST, (":", "-.", "--", "-")):
                pts = [(r["mu"], r["ecb"][ks]) for r in rr if "E1" in r["ecb"].get(ks, {})]
                if not pts:
                    continue
                lab = f"{'roll' if roll else 'no roll'}, ks = {ks}"
                mus = [m for m, _ in pts]
                axes[0].plot(mus, [1e-6 * e["E1"] for _, e in pts], ls=ls, marker=mk,
                             mfc="none", label=lab)
                axes[1].plot(mus, [e["f_ratio"] for _, e in pts], ls=ls, marker=mk, mfc="none",
                             label=lab)
                axes[2].plot(mus, [e["ratio"] for _, e in pts], ls=ls, marker=mk, mfc="none",
                             label=lab)
        mu = np.linspace(0, max(40, max(r["mu"] for r in ecb)), 200)
        axes[1].plot(mu, 1 / np.sqrt(1 + mu), "k-", lw=1, label="mass-loaded 1/sqrt(1+mu)")
        axes[2].axhline(1.0, color="k", lw=0.8)
        for ax, yl in zip(axes, ("E1 (MPa)", "f_ECB / f0", "E1 I1 / (E2 I2)")):
            ax.set_xlabel("mass ratio mu")
            ax.set_ylabel(yl)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=6)
        axes[1].legend(fontsize=6)
        fig.suptitle("Equivalent composite beam from each bending run's dw (paper Fig. 10; "
                     "ks in N/m^2, inf = bonded)", fontsize=10)
        fig.tight_layout()
        pngs["fig10"] = _save(fig, os.path.join(out, "fig10_ecb.png"))
    return pngs


# --------------------------------------------------------------------------------------------
# Claims


def claims(res):
    """(claim, ours, verdict) rows: verdict agrees / disagrees / not measured."""
    rows = []
    free = [r for r in res if r["kind"] == "free" and r.get("f_meas")]
    if free:
        dev = [abs(r["f1_vs_mass_loaded_pct"]) for r in free]
        worst = max(free, key=lambda r: abs(r["f1_vs_mass_loaded_pct"]))
        rows.append(("Free-vibration frequencies lie on the mass-loaded curve f0/sqrt(1+mu)",
                     f"largest deviation {worst['f1_vs_mass_loaded_pct']:+.1f} % "
                     f"({worst['name']}); all: " +
                     ", ".join(f"{r['name']} {r['f1_vs_mass_loaded_pct']:+.1f} %" for r in free),
                     "agrees" if max(dev) < 2 else "disagrees"))
        pairs = [(a, b) for a in free for b in free
                 if a["disks"] == b["disks"] and a["rolling"] and not b["rolling"]]
        if pairs:
            shift = [100 * (a["f_meas"] / b["f_meas"] - 1) for a, b in pairs]
            rows.append(("Rolling resistance does not shift the free-vibration frequency",
                         ", ".join(f"{a['disks']} disks {s:+.2f} %" for (a, _), s in
                                   zip(pairs, shift)),
                         "agrees" if max(abs(s) for s in shift) < 1 else "disagrees"))
            dec = [(a, b) for a, b in pairs if a.get("decay") and b.get("decay")]
            if dec:
                faster = [a["decay"] > b["decay"] for a, b in dec]
                lower = [a["peak_amplitude_m"] < b["peak_amplitude_m"] for a, b in dec]
                rows.append(("... but lowers the spectral peak and damps faster",
                             "; ".join(f"{a['disks']} disks: decay {a['decay']:.1f} vs "
                                       f"{b['decay']:.1f} /s, peak {a['peak_amplitude_m']:.3g}"
                                       f" vs {b['peak_amplitude_m']:.3g} m" for a, b in dec),
                             "agrees" if all(faster) and all(lower) else "disagrees"))
        up = [r for r in free if r.get("highest_midspan_m") is not None]
        if up:
            hi = max(up, key=lambda r: r["highest_midspan_m"])
            rows.append(("In free vibration the beam never rises above its straight position",
                         f"highest midspan {hi['highest_midspan_m']:.3g} m ({hi['name']})",
                         "agrees" if hi["highest_midspan_m"] <= 0 else "disagrees"))
    else:
        rows.append(("Free-vibration frequencies on the mass-loaded curve", "no free runs",
                     "not measured"))
    ecb = [r for r in res if r["kind"] == "bending" and r.get("ecb")
           and "E1" in r["ecb"].get("inf", {})]
    if ecb:
        def e1(r):
            return 1e-6 * r["ecb"]["inf"]["E1"]

        txt, ok = [], True
        for roll, thick_paper in ((True, 5.0), (False, 3.0)):
            rr = sorted((r for r in ecb if r["rolling"] == roll), key=lambda r: r["mu"])
            if len(rr) >= 2:
                thin, thick = e1(rr[0]), e1(rr[-1])
                txt.append(f"{'rolling' if roll else 'no rolling'}: {thin:.2f} MPa (mu = "
                           f"{rr[0]['mu']:.2f}) -> {thick:.2f} MPa (mu = {rr[-1]['mu']:.2f})")
                ok &= 8 / 1.5 <= thin <= 8 * 1.5 and thick_paper / 1.5 <= thick <= thick_paper * 1.5
            else:
                ok = False
        rows.append(("E1 ~ 8 -> 5 MPa (rolling) and 8 -> 3 MPa (no rolling), thin -> thick "
                     "layer (bonded ECB, ks = inf; agrees = each within a factor 1.5)",
                     "; ".join(txt) or "fewer than two layers", "agrees" if ok and txt
                     else "disagrees"))
        md = [(r["mu"], r["ecb"]["inf"]["f_ratio"] * math.sqrt(1 + r["mu"])) for r in ecb]
        low = [x for m, x in md if m <= 4]
        high = [x for m, x in md if m > 4]
        rows.append(("Mass-dominant regime up to mu ~ 4 (f_ECB within 2 % of the mass-loaded "
                     "beam), stiffening above (f_ECB more than 2 % above it)",
                     ", ".join(f"mu {m:.2f}: f_ECB sqrt(1+mu)/f0 = {x:.3f}" for m, x in md),
                     "agrees" if low and high and all(abs(x - 1) < 0.02 for x in low)
                     and all(x > 1.02 for x in high) else "disagrees" if low or high
                     else "not measured"))
        ratio = [(r["mu"], r["ecb"]["inf"]["ratio"]) for r in ecb]
        rows.append(("E1 I1 > E2 I2 above mu ~ 6 (and below it under)",
                     ", ".join(f"mu {m:.2f}: {x:.2f}" for m, x in ratio),
                     "agrees" if all((x > 1) == (m > 6) for m, x in ratio) else "disagrees"))
    else:
        for claim in ("E1 ~ 8 -> 5 MPa (rolling) and 8 -> 3 MPa (no rolling)",
                      "Mass-dominant regime up to mu ~ 4, stiffening above",
                      "E1 I1 > E2 I2 above mu ~ 6"):
            rows.append((claim, "no bending run with an ECB inversion (gleb_ecb)",
                         "not measured"))
    rows.append(("Arches at rest, their breakdown (1.3-1.375 s) and the inverted arch (2.05 s)",
                 "see the Fig. 7 analogue (force chains at those times)", "by eye"))
    return rows


# --------------------------------------------------------------------------------------------


def _f(x, fmt="{:.4g}"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def write(runs, out, args, wall, interrupted):
    runs_dir = os.path.join(out, "runs")
    res = []
    for r in runs:
        try:
            res.append(analyse(r, os.path.join(runs_dir, r.name + ".h5")))
        except Exception as e:  # noqa: BLE001 - a damaged file is named, the report goes on
            res.append({"name": r.name, "kind": r.kind, "disks": r.disks, "rolling": r.roll,
                        "status": "unreadable", "message": str(e), "sim_s": r.duration})
    pngs = figures(res, out, runs_dir)
    rows = claims(res)
    js = {"study": args.study, "quick": args.quick, "wall_s": wall, "interrupted": interrupted,
          "machine": f"{os.cpu_count()} cores", "runs": res, "figures": pngs,
          "claims": [{"claim": c, "ours": o, "verdict": v} for c, o, v in rows]}
    with open(os.path.join(out, "report.json"), "w") as f:
        json.dump(js, f, indent=1, default=float)
    L = [f"# gleb study `{args.study}`{' (--quick)' if args.quick else ''}", "",
         f"{len(runs)} runs, {sum(r.status in ('done', 'skipped') for r in runs)} complete; "
         f"this invocation {wall / 60:.1f} min wall on {os.cpu_count()} cores"
         f"{'; INTERRUPTED' if interrupted else ''}.", "",
         "## The paper's claims beside ours", "", "| claim | gleb | verdict |", "|---|---|---|"]
    L += [f"| {c} | {o} | **{v}** |" for c, o, v in rows]
    L += ["", "## Runs", "",
          "| run | status | wall (s) | simulated (s) | wall / simulated | file (MB) | note |",
          "|---|---|---|---|---|---|---|"]
    for r in res:
        w = r.get("wall_s")
        L.append(f"| {r['name']} | {r['status']} | {_f(w, '{:.0f}')} | {_f(r.get('sim_s'))} | "
                 f"{_f(w / r['sim_s'] if w else None, '{:.0f}')} | "
                 f"{_f(r.get('file_mb'), '{:.1f}')} | {r.get('message') or ''} |")
    free = [r for r in res if r["kind"] == "free" and r.get("mu") is not None]
    if free:
        L += ["", "## Free vibration", "",
              "f1: the spectrum's peak from the analysis start (above 5 Hz); the damped-sine fit "
              "over the fit window (its frequency is the one compared with the mass-loaded "
              "beam and in the claims), and again over its early and late parts (the amplitude "
              "dependence: "
              "friction damps a granular layer by amounts that depend on the amplitude).",
              "",
              "| run | mu | f0 (Hz) | f1 (Hz) | f0/sqrt(1+mu) (Hz) | fit f vs mass-loaded | "
              "fit window (s) | damped-sine f (Hz) | decay (1/s) | f early / late (Hz) | "
              "decay early / late (1/s) | highest midspan (m) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in free:
            fw = r.get("fit_window") or [None, None]
            L.append(f"| {r['name']} | {r['mu']:.2f} | {r['f0']:.3f} | {_f(r.get('f1'))} | "
                     f"{r['f_mass_loaded']:.3f} | {_f(r.get('f1_vs_mass_loaded_pct'), '{:+.2f} %')}"
                     f" | {_f(fw[0], '{:g}')}–{_f(fw[1], '{:g}')}"
                     f" | {_f(r.get('f_fit'))} ± {_f(r.get('f_fit_err'), '{:.2g}')} | "
                     f"{_f(r.get('decay'))} ± {_f(r.get('decay_err'), '{:.2g}')} | "
                     f"{_f(r.get('f_fit_early'))} / {_f(r.get('f_fit_late'))} | "
                     f"{_f(r.get('decay_early'))} / {_f(r.get('decay_late'))} | "
                     f"{_f(r.get('highest_midspan_m'), '{:.3g}')} |")
    bend = [r for r in res if r["kind"] == "bending" and r.get("mu") is not None]
    if bend:
        L += ["", "## Bending", "",
              "dw: the change of midspan deflection from the relaxed state (end of the "
              "relaxation) to the held load (last 20 % of the hold); E1 of the equivalent "
              "composite beam (docs/ecb.md) that deflects by dw under q0, for interface "
              "stiffnesses ks (N/m^2; the paper gives none), with f_ECB/f0 and E1I1/E2I2.", "",
              "| run | mu | q0 (N/m) | w relaxed (m) | w held (m) | dw (m) | " +
              " | ".join(f"E1 (MPa), ks = {k}" for k in KS_LIST) +
              " | f_ECB/f0 (ks = inf) | E1I1/E2I2 (ks = inf) |",
              "|---|---|---|---|---|---|" + "---|" * (len(KS_LIST) + 2)]
        for r in bend:
            e = r.get("ecb") or {}
            cells = [(_f(1e-6 * e[k]["E1"], "{:.3g}") if "E1" in e.get(k, {}) else
                      ("none" if k in e else "–")) for k in KS_LIST]
            inf = e.get("inf", {})
            L.append(f"| {r['name']} | {r['mu']:.2f} | {_f(r.get('q0'))} | "
                     f"{_f(r.get('w_relaxed'))} | {_f(r.get('w_held'))} | {_f(r.get('dw'))} | " +
                     " | ".join(cells) + f" | {_f(inf.get('f_ratio'))} | {_f(inf.get('ratio'))} |")
        errs = {r["name"]: v["error"] for r in bend for k, v in (r.get("ecb") or {}).items()
                if "error" in v and k == "inf"}
        for n, m in errs.items():
            L.append(f"\n{n}: {m}")
    L += ["", "## Figures", ""]
    for k, v in pngs.items():
        L += [f"### {k}", "", f"![{k}]({v})", ""]
    path = os.path.join(out, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
    return path

"""The report of the particle-size study (gleb_study size, docs/study.md "Particle size"):
DIR/report.md, DIR/report.json and PNGs.

Per run (a layer of the 159-disk layer's height and mass made of disks of mean radius R, on the
clamped beam, scenes/size/): free vibration from the straight beam, then push-up bending.
- the packing as the run has it: disks, mean radius, height H (2 x the centre of mass above the
  support) and mass at t = 0, against the targets (held to HOLD = 1 %), and H again in the
  relaxed state (above the sagged beam, at the end of the free vibration);
- free vibration: the damped-sine fit of the mean beam displacement over [FREE_FROM, t_free]
  (frequency, decay rate), f/f0 beside the mass-loaded f0/sqrt(1+mu);
- bending: the change of the midspan deflection dw from the relaxed state to the held load,
  each level the constant of a damped sine fitted over the free vibration and over the hold
  (with its standard error), the stiffening 1 - dw/(the beam alone's deflection), and E1 of the
  equivalent composite beam (build/tools/gleb_ecb with the run's H and mass, docs/ecb.md) for
  ks = 1e4, 1e5, 1e6 N/m^2 and infinity (bonded);
- the 2D effective-medium estimate of the layer's modulus from the run's own contact network
  at the end of the free vibration (uniform strain, Bathurst & Rothenburg 1988):
      E_2D = (1 + a)/(3 + a) * sum_c k_c l_c^2 / (W H),   E1_EM = E_2D / h,
  k_c the 2D Hertz stiffness of contact c at its force (SPEC sec. 2: pi E* h (1/L + 1/L^2),
  L = ln(4 R*/xi)), l_c = r_i + r_j its branch length, a = k_t/k_n of the Mindlin law at
  zero slip (6 G*/(E* (1 + 1/L))), W the width, h the disks' thickness. With a contact
  density Z N/(2 W H) and l = 2R it is (2 Z phi / pi)(1 + a)/(3 + a) k_n / h: no explicit R,
  and at a given stress the 2D Hertz k_n does not depend on R either (the force per contact
  ~ sigma R h, the overlap ~ R, so R*/xi is fixed): the effective medium predicts E1 and
  f/f0 independent of particle size at the same Z, phi and depth. f_EM: the ECB's frequency
  with E1_EM (bonded).
"""
import json
import math
import os
import subprocess

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import plot_run  # noqa: E402
import study_report  # noqa: E402 - the damped-sine fit, the chains grid

_f = study_report._f  # a table cell: "–" for a missing or non-finite number

HOLD = 0.01  # the packings hold the target height and mass to 1 %
FREE_FROM = 0.02  # s: the fit starts after the layer has landed (as the paper study)
KS_LIST = study_report.KS_LIST


def _ecb_tool():
    here = os.path.dirname(os.path.abspath(__file__))
    for c in (os.environ.get("GLEB_ECB"), os.path.join(here, "..", "build", "tools", "gleb_ecb"),
              os.path.join(here, "gleb_ecb")):
        if c and os.access(c, os.X_OK):
            return c
    return None


def ecb(height, mass, b1, q0, dw=None, e1=None, L=0.1):
    """{ks: {E1, f_ecb, f_ratio}} from the deflection dw, or {f_ecb, f_ratio} for E1 = e1."""
    import re

    exe = _ecb_tool()
    if not exe:
        return None
    args = [exe, "--length", repr(L), "--height", repr(height), "--rho1", repr(mass / (L * height * b1)),
            "--disk-thickness", repr(b1), "--q0", repr(q0)]
    if e1 is not None:
        p = subprocess.run(args + ["--e1", repr(e1), "--ks", "inf"], capture_output=True,
                           text=True, timeout=60)
        if p.returncode != 0:
            raise RuntimeError(f"gleb_ecb failed ({p.returncode}): {p.stderr.strip()[-300:]}")
        m = re.search(r"deflection\s*([-0-9.eE+]+) m\s+f_ECB =\s*([-0-9.eE+]+) Hz\s+"
                      r"f_ECB/f0 =\s*([-0-9.eE+]+)", p.stdout)
        b = re.search(r"bare-beam deflection ([-0-9.eE+]+) m", p.stdout)
        return dict(deflection=float(m.group(1)), f_ecb=float(m.group(2)),
                    f_ratio=float(m.group(3)), bare=float(b.group(1))) if m and b else None
    p = subprocess.run(args + ["--deflection", repr(dw), "--ks", *KS_LIST], capture_output=True,
                       text=True, timeout=60)
    if p.returncode not in (0, 2):  # 2: some ks had no E1 (each named in its line)
        raise RuntimeError(f"gleb_ecb failed ({p.returncode}): {p.stderr.strip()[-300:]}")
    res = {}
    for ln in p.stdout.splitlines():
        m = re.match(r"\s*ks = (\S+)\s+E1 =\s*([-0-9.eE+]+) MPa\s+E1I1/E2I2 =\s*([-0-9.eE+]+)"
                     r"\s+f_ECB =\s*([-0-9.eE+]+) Hz\s+f_ECB/f0 =\s*([-0-9.eE+]+)", ln)
        if m:
            k = next((x for x in KS_LIST if float(x) == float(m.group(1))), m.group(1))
            res[k] = dict(E1=float(m.group(2)) * 1e6, f_ecb=float(m.group(4)),
                          f_ratio=float(m.group(5)))
        m = re.match(r"\s*ks = (\S+)\s+ecb: (.*)", ln)
        if m:
            k = next((x for x in KS_LIST if float(x) == float(m.group(1))), m.group(1))
            res[k] = dict(error=m.group(2))
    return res


BETA1_L = 4.730040744862704  # clamped-clamped, first mode


def mode_shape(x, L):
    """The clamped-clamped beam's first mode shape at x (any normalisation)."""
    b = BETA1_L / L
    sig = (math.cosh(BETA1_L) - math.cos(BETA1_L)) / (math.sinh(BETA1_L) - math.sin(BETA1_L))
    x = np.asarray(x, float)
    return np.cosh(b * x) - np.cos(b * x) - sig * (np.sinh(b * x) - np.sin(b * x))


def placed_mass_frequency(f0, m_beam, L, x, m):
    """The first frequency of the beam carrying the disks as point masses where they are
    (Rayleigh, the bare beam's mode): f0 / sqrt(1 + sum m_i phi(x_i)^2 / (m_beam <phi^2>)).
    A uniform layer gives f0/sqrt(1 + mu); a layer heavier near midspan, less."""
    xs = np.linspace(0.0, L, 20001)
    phi2 = float(np.mean(mode_shape(xs, L) ** 2))
    return f0 / math.sqrt(1 + float(np.sum(m * mode_shape(x, L) ** 2)) / (m_beam * phi2))


def _level(t, y, a, b):
    """(level, its standard error) of y over [a, b]: the constant of a damped sine fitted
    there, or (None, None) when the fit fails or its constant lies outside the signal's range
    (the report then names no deflection)."""
    sel = (t >= a) & (t <= b)
    if sel.sum() < 16:
        return None, None
    fit = study_report.damped_sine_fit(t[sel], y[sel])
    if fit is None or not (np.min(y[sel]) <= fit[0][4] <= np.max(y[sel])):
        return None, None
    return float(fit[0][4]), float(fit[1][4])


def layer_height(y, m, base):
    """H = 2 x the centre of mass above the support (base: scalar or per disk)."""
    return float(2 * np.sum(m * (y - base)) / np.sum(m))


def effective_medium(g, W, H, E, nu, h):
    """(E1_EM Pa, Z, contacts) from a chains snapshot's disk-disk contacts (equal materials)."""
    a, b = np.asarray(g["body_a"][...]), np.asarray(g["body_b"][...])
    fn = np.asarray(g["fn"][...], float)
    r = np.asarray(g["disk_r"][...], float)
    sel = (b >= 0) & (fn > 0)
    E_star = E / (2 * (1 - nu * nu))
    G = E / (2 * (1 + nu))
    G_star = G / (2 * (2 - nu))
    ks, l2, alphas = [], [], []
    for i, j, F in zip(a[sel], b[sel], fn[sel]):
        Rs = r[i] * r[j] / (r[i] + r[j])
        # F = pi E* h xi / ln(4 R*/xi): fixed point on xi (L varies slowly; contraction 1/L),
        # from xi = 1e-9 R* (L ~ 22: far below any overlap the DEM allows)
        xi = 1e-9 * Rs
        for _ in range(60):
            L = math.log(4 * Rs / xi)
            xi = F * L / (math.pi * E_star * h)
        L = math.log(4 * Rs / xi)
        ks.append(math.pi * E_star * h * (1 / L + 1 / L ** 2))
        l2.append((r[i] + r[j]) ** 2)
        alphas.append(6 * G_star / (E_star * (1 + 1 / L)))
    if not ks:
        return None, 0.0, 0
    al = float(np.mean(alphas))
    e2d = (1 + al) / (3 + al) * float(np.sum(np.asarray(ks) * np.asarray(l2))) / (W * H)
    return e2d / h, 2.0 * len(ks) / len(r), len(ks)


def analyse(run, path):
    import h5py

    out = {"name": run.name, "packing": run.packing, "seed": run.seed, "disks": run.disks,
           "status": run.status, "wall_s": run.wall, "sim_s": run.duration,
           "file_mb": run.size / 1e6 if run.size else None, "message": run.message,
           "target_height": run.target_height, "target_mass": run.target_mass}
    if run.status not in ("done", "skipped"):
        return out
    with h5py.File(path, "r") as f:
        sc = study_report._scene(f)
        beam, dem = sc.get("beam", {}), sc.get("dem", {})
        m = f["dem/mass"][...]
        r = f["dem/radius"][...]
        td = f["dem/time"][...]
        i0 = int(np.argmin(np.abs(td)))
        y_base = float(beam["thickness"]) / 2  # the beam's top fibre, where the layer stands
        H0 = layer_height(f["dem/y"][i0], m, y_base)
        M = float(np.sum(m))
        W = float(beam["length"])
        b1 = float((dem.get("layer") or {})["thickness"])  # the disks' (out-of-plane) thickness
        env = [(float(a), float(v)) for a, v in beam["loads"][0]["envelope"]]
        q0 = max((v for _, v in env), key=abs)
        t_free = next((a for a, v in env if a > 0 and v == 0.0), None)
        t_hold = next((a for a, v in env if v == q0), None)
        if t_free is None or t_hold is None or q0 == 0:
            raise ValueError("the scene's load envelope has no unloaded start, no load or no "
                             f"hold: {env}")
        # the fits start after the layer has landed (a --quick run: after 4 % of t_free)
        t_from = min(FREE_FROM, 0.04 * t_free)
        m_beam = plot_run.beam_mass(beam)
        mu = M / m_beam
        f0 = plot_run.beam_frequency_closed_form(beam)
        out.update(mean_radius=float(np.mean(r)), radius_min=float(np.min(r)),
                   radius_max=float(np.max(r)), height=H0, mass=M,
                   height_dev=H0 / run.target_height - 1, mass_dev=M / run.target_mass - 1,
                   area_fraction=float(np.sum(math.pi * r * r)) / (W * H0), mu=mu, f0=f0,
                   f_mass_loaded=f0 / math.sqrt(1 + mu), q0=q0, t_free=t_free,
                   dt=float(dem.get("dt", 0)))
        # The relaxed layer: above the sagged beam (w interpolated at each disk)
        names = plot_run.snapshot_names(f)
        snap = min(names, key=lambda n: abs(float(f["chains"][n].attrs["time"]) - t_free))
        g = f["chains"][snap]
        xb = f["beam/x"][...]
        tb = f["beam/time"][...]
        k = int(np.argmin(np.abs(tb - float(g.attrs["time"]))))
        wb = np.interp(np.asarray(g["disk_x"][...]), xb, f["beam/w"][k])
        out["height_relaxed"] = layer_height(np.asarray(g["disk_y"][...]), m, y_base + wb)
        out["f_placed_mass"] = placed_mass_frequency(f0, m_beam, W, np.asarray(g["disk_x"][...]),
                                                     m)
        disk = (dem.get("layer") or (dem.get("disks") or [{}])[0])
        e1_em, Z, nc = effective_medium(g, W, H0, float(disk.get("youngs_modulus", 1e9)),
                                        float(disk.get("poisson_ratio", 0.3)), b1)
        out.update(E1_em=e1_em, coordination=Z, contacts=nc)
        # Free vibration
        t, w = study_report._mean_w(f)
        fit = (t >= t_from) & (t <= t_free)
        lam, dlam, fr, dfr = study_report.damped_sine(t[fit], w[fit])
        out.update(decay=lam, decay_err=dlam, f_fit=fr, f_fit_err=dfr)
        out["f_ratio"] = fr / f0 if fr else None
        out["f_vs_mass_loaded_pct"] = 100 * (fr / out["f_mass_loaded"] - 1) if fr else None
        out["f_vs_placed_mass_pct"] = 100 * (fr / out["f_placed_mass"] - 1) if fr else None
        # Bending: the relaxed and the held midspan deflection are the constant of a damped
        # sine fitted over the free vibration and over the hold (the layers that barely damp
        # ring through both: a plain mean over a part of a period would be off by up to
        # 1/(pi x periods) of the ringing's amplitude, more than the layer's stiffening).
        tm, wm = study_report._midspan(f)
        (w_relax, e_relax), (w_held, e_held) = (_level(tm, wm, t_from, t_free),
                                                _level(tm, wm, t_hold + t_from, float(tm[-1])))
        ok = w_relax is not None and w_held is not None
        dw = w_held - w_relax if ok else None
        out.update(w_relaxed=w_relax, w_held=w_held, dw=dw,
                   dw_err=math.hypot(e_relax, e_held) if ok else None)
    em = ecb(H0, M, b1, q0, e1=e1_em or 1e3, L=W)
    out["dw_bare"] = em.get("bare") if em else None  # the beam's own deflection under q0
    if dw and out["dw_bare"]:
        out["stiffening_pct"] = 100 * (1 - dw / out["dw_bare"])
        out["stiffening_err_pct"] = 100 * out["dw_err"] / abs(out["dw_bare"])
    out["ecb"] = ecb(H0, M, b1, q0, dw=dw, L=W) if dw and (dw > 0) == (q0 > 0) else None
    out["em"] = em if e1_em else None
    return out


def _stiff(r):
    if r.get("stiffening_pct") is None:
        return "–"
    return f"{r['stiffening_pct']:+.3f} ± {r.get('stiffening_err_pct') or 0:.3f} %"


def _e1(r, ks="inf"):
    e = (r.get("ecb") or {}).get(ks, {})
    return e.get("E1")


def figures(res, out, runs_dir):
    pngs = {}
    ok = [r for r in res if r.get("f0")]
    if not ok:
        return pngs
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    floor = 1e-3  # MPa: where a run without an E1 (dw above the beam alone's) is drawn
    for packing, mk, col in (("hexagonal", "o", "C0"), ("random", "s", "C1")):
        rr = sorted((r for r in ok if r["packing"] == packing), key=lambda r: r["mean_radius"])
        if not rr:
            continue
        R = np.array([1e3 * r["mean_radius"] for r in rr])
        e1 = np.array([(1e-6 * _e1(r)) if _e1(r) else np.nan for r in rr])
        em = np.array([(1e-6 * r["E1_em"]) if r.get("E1_em") else np.nan for r in rr])
        axes[0].plot(R, e1, mk, color=col, ls="none",
                     label=f"{packing}: E1 from bending (ECB, bonded)")
        none = np.isnan(e1)
        if none.any():
            axes[0].plot(R[none], np.full(none.sum(), floor), "v", color=col, ls="none",
                         label=f"{packing}: no E1 >= 1 kPa (dw = the beam alone's)")
        axes[0].plot(R, em, mk, color=col, ls="none", mfc="none",
                     label=f"{packing}: 2D effective medium (uniform strain)")
        fr = [r["f_ratio"] if r.get("f_ratio") else np.nan for r in rr]
        axes[1].plot(R, fr, mk, color=col, ls="none", label=f"{packing}: free vibration")
        fp = [r["f_placed_mass"] / r["f0"] if r.get("f_placed_mass") else np.nan for r in rr]
        axes[1].plot(R, fp, "x", color=col, ls="none",
                     label=f"{packing}: the disks' masses where they are")
        fe = [r["em"]["f_ratio"] if r.get("em") else np.nan for r in rr]
        axes[1].plot(R, fe, mk, color=col, ls="none", mfc="none",
                     label=f"{packing}: ECB with E1_EM (bonded)")
        axes[2].plot(R, [r.get("f_vs_placed_mass_pct", np.nan) for r in rr], mk, color=col,
                     ls="none", label=f"{packing}: f against the disks' masses where they are")
        axes[2].plot(R, [r.get("stiffening_pct", np.nan) for r in rr], mk, color=col, ls="none",
                     mfc="none", label=f"{packing}: bending stiffening, 1 - dw / beam alone")
    fml = np.mean([r["f_mass_loaded"] / r["f0"] for r in ok])
    axes[1].axhline(fml, color="k", ls="--", lw=0.8, label="mass-loaded f0/sqrt(1+mu)")
    axes[2].axhline(0.0, color="k", lw=0.6)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("mean disk radius R (mm)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("E1 (MPa)")
    axes[0].set_title("layer modulus (same height and mass; effective medium: no R)",
                      fontsize=9)
    axes[1].set_ylabel("f / f0")
    axes[1].set_title("first frequency", fontsize=9)
    axes[2].set_ylabel("%")
    axes[2].set_title("what the layer adds beyond its mass", fontsize=9)
    fig.tight_layout()
    pngs["E1, f/f0 and the layer's stiffening against the disk radius"] = os.path.basename(
        study_report._save(fig, os.path.join(out, "size_e1_f.png")))
    # The packings and their force chains, relaxed and under the held load: the left end
    png = packings_figure(ok, runs_dir, os.path.join(out, "size_packings.png"))
    if png:
        pngs["the packings' left end (x < 20 mm) with their force chains: relaxed at the end "
             "of the free vibration, and under the held load"] = os.path.basename(png)
    return pngs


def packings_figure(res, runs_dir, png, x_max=0.02):
    """One row per run, two columns (the first and the last chains snapshot): the disks with
    x < x_max and the chains of F >= F_max/100 (F_max of the run, the paper's line rule)."""
    import h5py
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    rows = [r for r in res if os.path.exists(os.path.join(runs_dir, r["name"] + ".h5"))]
    if not rows:
        return None
    fig, axes = plt.subplots(len(rows), 2, figsize=(10, 0.9 * len(rows) + 0.5), squeeze=False)
    for row, r in zip(axes, rows):
        with h5py.File(os.path.join(runs_dir, r["name"] + ".h5"), "r") as f:
            names = plot_run.snapshot_names(f)
            fmax = plot_run.run_f_max(f)
            for ax, name in zip(row, (names[0], names[-1]) if names else ()):
                g = f["chains"][name]
                dx, dy, dr = (np.asarray(g[k][...], float) for k in ("disk_x", "disk_y", "disk_r"))
                sel = dx - dr < x_max
                ax.add_collection(PatchCollection(
                    [Circle((x, y), q) for x, y, q in zip(dx[sel], dy[sel], dr[sel])],
                    facecolor="#e0e0e0", edgecolor="#a0a0a0", lw=0.3))
                segs, widths, _ = plot_run.chain_lines(g, fmax)
                if len(segs):
                    ax.add_collection(LineCollection(segs, linewidths=0.6 * np.asarray(widths),
                                                     colors="red"))
                ax.set_xlim(0, x_max)
                ax.set_ylim(-2e-4, 3.0e-3)
                ax.set_aspect("equal")
                ax.set_yticks([])
                ax.tick_params(labelsize=6)
                ax.set_title(f"{r['name']} (R = {1e3 * r['mean_radius']:.3g} mm), t = "
                             f"{float(g.attrs.get('time', float('nan'))):.3g} s", fontsize=7)
    fig.tight_layout()
    return study_report._save(fig, png)


def write(runs, out, args, wall, interrupted):
    runs_dir = os.path.join(out, "runs")
    res = []
    for r in runs:
        try:
            res.append(analyse(r, os.path.join(runs_dir, r.name + ".h5")))
        except Exception as e:  # noqa: BLE001 - a damaged file is named, the report goes on
            res.append({"name": r.name, "packing": r.packing, "seed": r.seed, "disks": r.disks,
                        "status": "unreadable", "message": str(e), "sim_s": r.duration,
                        "wall_s": r.wall})
    pngs = figures(res, out, runs_dir)
    js = {"study": args.study, "quick": args.quick, "wall_s": wall, "interrupted": interrupted,
          "machine": f"{os.cpu_count()} cores", "hold": HOLD, "runs": res, "figures": pngs}
    with open(os.path.join(out, "report.json"), "w") as f:
        json.dump(js, f, indent=1, default=float)
    ok = [r for r in res if r.get("f0")]
    L = [f"# gleb study `size`{' (--quick)' if args.quick else ''}: the particle-size "
         "dependence of the layer's stiffness", "",
         f"{len(runs)} runs, {sum(r.status in ('done', 'skipped') for r in runs)} complete; "
         f"this invocation {wall / 60:.1f} min wall on {os.cpu_count()} cores"
         f"{'; INTERRUPTED' if interrupted else ''}. Each run: a layer of the 159-disk "
         "Table-1 layer's height and mass (scenes/size/generate.py) with rolling resistance, "
         "released on the straight clamped beam (free vibration), then pushed up by a uniform "
         "load ramping to the 159-disk layer's q0 and held (bending). docs/study.md, "
         "'Particle size', says how each figure is found.", ""]
    if ok:
        L += ["## The packings as run", "",
              f"H: twice the centre of mass above the support; held: |H/H_target - 1| and "
              f"|M/M_target - 1| <= {100 * HOLD:g} %.", "",
              "| run | packing | disks | mean R (mm) | R min-max (mm) | H (mm) | H vs target "
              "| mass vs target | H relaxed on the beam (mm) | area fraction | Z (disk-disk) "
              "| dem.dt (s) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in ok:
            held = abs(r["height_dev"]) <= HOLD and abs(r["mass_dev"]) <= HOLD
            L.append(f"| {r['name']} | {r['packing']}{'' if r['seed'] is None else ', seed ' + str(r['seed'])} "
                     f"| {r['disks']} | {1e3 * r['mean_radius']:.4g} | "
                     f"{1e3 * r['radius_min']:.3g}-{1e3 * r['radius_max']:.3g} | "
                     f"{1e3 * r['height']:.4g} | {100 * r['height_dev']:+.2f} % | "
                     f"{100 * r['mass_dev']:+.2f} %{'' if held else ' **NOT HELD**'} | "
                     f"{1e3 * r['height_relaxed']:.4g} | {r['area_fraction']:.3f} | "
                     f"{r['coordination']:.2f} | {r['dt']:.3g} |")
        L += ["", "## Stiffness and frequency against the disk radius", "",
              "dw: the change of the midspan deflection from the relaxed layer to the held "
              "load (each the constant of a damped sine fitted over the free vibration and "
              "over the hold, ± its standard error); the beam alone: its deflection under q0 without the layer; "
              "stiffening: 1 - dw / (the beam alone), the layer's whole effect on bending. "
              "E1: the equivalent composite beam's layer modulus reproducing dw "
              "(ks in N/m^2; inf = bonded; 'none': dw is closer to the beam alone's than the "
              "deflection with E1 = 1 kPa, the least the inversion tries). E1_EM: the 2D effective-medium "
              "(uniform-strain) estimate from the run's own contacts, f_EM/f0 the bonded ECB's "
              "frequency with it. f: the damped-sine fit of the free vibration; the mass-loaded beam "
              "f0/sqrt(1+mu) spreads the layer's mass evenly, 'the disks' masses where they are' "
              "puts each disk's mass on the beam at its x in the relaxed state (Rayleigh with the "
              "bare beam's first mode): the frequency of a layer that is mass and nothing else.",
              "",
              "| run | mean R (mm) | mu | dw (mm) | the beam alone (mm) | stiffening | " +
              " | ".join(f"E1 (MPa), ks = {k}" for k in KS_LIST) +
              " | E1_EM (MPa) | f (Hz) | f/f0 | f vs mass-loaded | f vs the disks' masses where "
              "they are | decay (1/s) | f_ECB/f0 (ks = inf) | f_EM/f0 |",
              "|---|---|---|---|---|---|" + "---|" * len(KS_LIST) +
              "---|---|---|---|---|---|---|---|"]
        for r in ok:
            e = r.get("ecb") or {}
            cells = [_f(1e-6 * e[k]["E1"], "{:.3g}") if "E1" in e.get(k, {}) else
                     ("none" if "error" in e.get(k, {}) else "–") for k in KS_LIST]
            L.append(f"| {r['name']} | {1e3 * r['mean_radius']:.4g} | {r['mu']:.3f} | "
                     f"{_f(1e3 * r['dw'] if r.get('dw') else None, '{:.5g}')} | "
                     f"{_f(1e3 * r['dw_bare'] if r.get('dw_bare') else None, '{:.5g}')} | "
                     f"{_stiff(r)} | "
                     + " | ".join(cells) +
                     f" | {_f(1e-6 * r['E1_em'] if r.get('E1_em') else None, '{:.3g}')} | "
                     f"{_f(r.get('f_fit'), '{:.3f}')} | {_f(r.get('f_ratio'), '{:.4f}')} | "
                     f"{_f(r.get('f_vs_mass_loaded_pct'), '{:+.2f} %')} | "
                     f"{_f(r.get('f_vs_placed_mass_pct'), '{:+.2f} %')} | "
                     f"{_f(r.get('decay'), '{:.3g}')} | "
                     f"{_f(e.get('inf', {}).get('f_ratio'), '{:.4f}')} | "
                     f"{_f((r.get('em') or {}).get('f_ratio'), '{:.4f}')} |")
        L += ["", "### What it says (computed from the table)", ""]
        for packing in ("hexagonal", "random"):
            rr = sorted((r for r in ok if r["packing"] == packing), key=lambda r: r["mean_radius"])
            if not rr:
                continue
            lo, hi = rr[0], rr[-1]
            st = [r["stiffening_pct"] for r in rr if r.get("stiffening_pct") is not None]
            e1 = [_e1(r) for r in rr if _e1(r)]
            em = [r["E1_em"] for r in rr if r.get("E1_em")]
            fr = [r["f_ratio"] for r in rr if r.get("f_ratio")]
            dec = [r["decay"] for r in rr if r.get("decay") is not None]
            parts = [f"R = {1e3 * lo['mean_radius']:.3g}-{1e3 * hi['mean_radius']:.3g} mm "
                     f"(x{hi['mean_radius'] / lo['mean_radius']:.2f}), {len(rr)} runs"]
            if st:
                parts.append("the layer stiffens the beam in bending by "
                             + ", ".join(f"{v:+.2f} %" for v in st) + " (small R first)")
            if e1:
                parts.append(f"bonded E1 {1e-6 * min(e1):.3g}-{1e-6 * max(e1):.3g} MPa"
                             + (f" ({len(rr) - len(e1)} with none)" if len(e1) < len(rr) else ""))
            if em:
                parts.append(f"the effective medium {1e-6 * min(em):.3g}-{1e-6 * max(em):.3g} MPa")
            if fr:
                parts.append(f"f/f0 {min(fr):.4f}-{max(fr):.4f} against the mass-loaded "
                             f"{lo['f_mass_loaded'] / lo['f0']:.4f}")
            if dec:
                parts.append("decay " + ", ".join(f"{v:.3g}" for v in dec) + " /s")
            L.append(f"- {packing}: " + "; ".join(parts) + ".")
    L += ["", "## Figures", ""]
    for k, v in pngs.items():
        L += [f"![{k}]({v})", ""]
    L += ["## Runs", "", "| run | status | wall (s) | simulated (s) | wall / simulated | "
          "file (MB) | note |", "|---|---|---|---|---|---|---|"]
    for r in res:
        w = r.get("wall_s")
        L.append(f"| {r['name']} | {r['status']} | {_f(w, '{:.0f}')} | {_f(r.get('sim_s'))} | "
                 f"{_f(w / r['sim_s'] if w else None, '{:.0f}')} | "
                 f"{_f(r.get('file_mb'), '{:.1f}')} | {r.get('message') or ''} |")
    path = os.path.join(out, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
    return path

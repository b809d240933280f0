#!/usr/bin/env python3
"""An independent, straightforward implementation of docs/design.md §2 evaluation.

Reads a study folder of sessions (the Python ROS 2 MCAP reader), pre-processes
every recording the plain way (sessions_reference.align_plain), fits the four
mappings from points (scikit-image's SimilarityTransform for the similarity
and each variable-similarity segment, numpy.linalg.lstsq for the affine map
and the planes), runs tests 1–4, the two-way ANOVA (statsmodels AnovaRM for
F and p), Tukey-Kramer (scipy.stats.studentized_range), and the recovery
against truth.json; prints the validation JSON. tests/it/validate.rs
hard-codes its numbers for a study written by
`warpbench simulate --seed 31 --subjects 3 --only …`.

Run:  pip install numpy scipy scikit-image statsmodels pandas mcap mcap-ros2-support
      python3 tests/reference/validate_reference.py STUDY_DIR [SEGMENT_S]
"""
import json
import os
import sys
import warnings

import numpy as np
import pandas as pd
from scipy.stats import f as f_dist, studentized_range
from skimage.transform import SimilarityTransform
from statsmodels.stats.anova import AnovaRM

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sessions_reference as sr  # noqa: E402

warnings.filterwarnings("ignore", category=FutureWarning)
MODELS = ["traditional", "similarity", "affine", "variable_similarity"]


def prepare(path):
    """Aligned, trimmed pairs with their robot sample indices (plain numpy)."""
    from mcap.reader import make_reader

    s = sr.read_points(path)
    h = np.array(s["/human/hand"], dtype=float)
    r = np.array(s["/robot/hand"], dtype=float)
    h_ns = np.array([p[0] for p in s["/human/hand"]], dtype=np.int64)
    r_ns = np.array([p[0] for p in s["/robot/hand"]], dtype=np.int64)
    g = (((h_ns - h_ns[0]) * 120 + 500_000_000) // 1_000_000_000).astype(int)
    G = g[-1] + 1
    human = np.zeros((G, 2))
    valid = np.zeros(G, bool)
    human[g] = h[:, 1:]
    valid[g] = True
    M = int((r_ns[-1] - r_ns[0]) * 120 // 1_000_000_000) + 1
    t_r = (r_ns - r_ns[0]) * 1e-9
    tk = np.arange(M) / 120.0
    robot = np.column_stack([np.interp(tk, t_r, r[:, 1]), np.interp(tk, t_r, r[:, 2])])
    j = sr.align_plain(path)["offset_samples"]
    k = np.arange(20 * 120, (M - 1) - 2 * 120 + 1)
    k = k[(k + j >= 0) & (k + j < G)]
    k = k[valid[k + j]]
    with open(path, "rb") as f:
        meta = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}["warpbench"]
    return {"h": human[k + j], "r": robot[k], "k": k, "offset": j, "meta": meta}


def similarity(h, r):
    tf = SimilarityTransform()
    assert tf.estimate(h, r)
    return tf.scale, tf.rotation, np.asarray(tf.translation)


def apply_similarity(h, c, th, g):
    T = np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    return c * h @ T + g


def fit(model, recs, arms):
    h = np.vstack([x["h"] for x in recs])
    r = np.vstack([x["r"] for x in recs])
    if model == "traditional":
        s = arms[1] / arms[0]
        g = r.mean(0) - s * h.mean(0)
        return lambda p: s * p + g
    if model == "similarity":
        c, th, g = similarity(h, r)
        return lambda p: apply_similarity(p, c, th, g)
    if model == "affine":
        coef, *_ = np.linalg.lstsq(np.column_stack([h, np.ones(len(h))]), r, rcond=None)
        return lambda p: p @ coef[:2] + coef[2]
    n = int(round(SEGMENT_S * 120))
    rows, params = [], []
    for x in recs:
        k = x["k"]
        start = k[0]
        while start + n - 1 <= k[-1]:
            sel = (k >= start) & (k < start + n)
            start += n
            if sel.sum() != n:
                continue
            hs, rs = x["h"][sel], x["r"][sel]
            if np.sqrt(np.mean(np.sum((hs - hs.mean(0)) ** 2, axis=1))) < 0.005:
                continue
            c, th, g = similarity(hs, rs)
            rows.append([hs[0, 0], hs[0, 1], 1.0])
            params.append([th, c, g[0], g[1]])
    P, *_ = np.linalg.lstsq(np.array(rows), np.array(params), rcond=None)

    def apply(p):
        u = np.column_stack([p, np.ones(len(p))])
        th, c, gx, gy = (u @ P).T
        x = c * (p[:, 0] * np.cos(th) - p[:, 1] * np.sin(th)) + gx
        y = c * (p[:, 0] * np.sin(th) + p[:, 1] * np.cos(th)) + gy
        return np.column_stack([x, y])

    return apply


def error(f, h, r):
    fh = f(h)
    d = np.linalg.norm((fh - fh.mean(0)) - (r - r.mean(0)), axis=1)
    return float(np.median(d))


def half(x, which):
    n = len(x["h"]) // 2
    sl = slice(0, n) if which == 0 else slice(n, None)
    return {"h": x["h"][sl], "r": x["r"][sl], "k": x["k"][sl]}


def main():
    global SEGMENT_S
    study = sys.argv[1]
    SEGMENT_S = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5
    recs = {}
    for root, _, files in os.walk(study):
        for name in files:
            if name.endswith(".mcap"):
                recs[name[:-5]] = prepare(os.path.join(root, name))
    subjects = sorted({x["meta"]["subject"] for x in recs.values()})
    by_subject = {s: sorted(n for n, x in recs.items() if x["meta"]["subject"] == s) for s in subjects}
    arms = {n: (float(x["meta"]["human_arm_m"]), float(x["meta"]["robot_arm_m"])) for n, x in recs.items()}
    out = {"segment_s": SEGMENT_S, "recordings": {}, "tests": [], "skipped": []}
    for n, x in sorted(recs.items()):
        out["recordings"][n] = {"subject": x["meta"]["subject"], "offset_samples": int(x["offset"]), "pairs": len(x["k"])}
    for test in [1, 2, 3, 4]:
        table = {}
        for s in subjects:
            errs = {m: [] for m in MODELS}
            for n in by_subject[s]:
                if test == 1:
                    train, val = [recs[n]], recs[n]
                elif test == 2:
                    train, val = [half(recs[n], 0)], half(recs[n], 1)
                elif test == 3:
                    train, val = [recs[o] for o in by_subject[s] if o != n], recs[n]
                else:
                    train, val = [recs[o] for t in subjects if t != s for o in by_subject[t]], recs[n]
                for m in MODELS:
                    errs[m].append(error(fit(m, train, arms[n]), val["h"], val["r"]))
            table[s] = {m: float(np.mean(v)) for m, v in errs.items()}
        X = np.array([[table[s][m] for m in MODELS] for s in subjects])
        nsub, k = X.shape
        grand = X.mean()
        ss_model = nsub * ((X.mean(0) - grand) ** 2).sum()
        ss_subj = k * ((X.mean(1) - grand) ** 2).sum()
        ss_total = ((X - grand) ** 2).sum()
        ss_err = ss_total - ss_model - ss_subj
        df_err = (k - 1) * (nsub - 1)
        ms_err = ss_err / df_err
        df = pd.DataFrame([{"subject": s, "model": m, "error": table[s][m]} for s in subjects for m in MODELS])
        aov = AnovaRM(df, "error", "subject", within=["model"]).fit().anova_table
        F, p = float(aov["F Value"].iloc[0]), float(aov["Pr > F"].iloc[0])
        assert abs(F - (ss_model / (k - 1)) / ms_err) < 1e-9 * F
        assert abs(p - f_dist.sf(F, k - 1, df_err)) < 1e-12
        tukey = []
        means = X.mean(0)
        for a in range(k):
            for b in range(a + 1, k):
                q = abs(means[a] - means[b]) / np.sqrt(ms_err / nsub)
                pq = float(studentized_range.sf(q, k, df_err))
                tukey.append({"a": MODELS[a], "b": MODELS[b], "diff_m": float(means[a] - means[b]), "q": float(q),
                              "p": pq, "significant": bool(pq < 0.05)})
        out["tests"].append({"test": test, "mean_error_m": table, "anova": {
            "F": F, "df_model": k - 1, "df_error": df_err, "p": p, "eta_squared": float(ss_model / ss_total),
            "partial_eta_squared": float(ss_model / (ss_model + ss_err)), "tukey": tukey}})
    truth_path = os.path.join(study, "truth.json")
    if os.path.exists(truth_path):
        truth = json.load(open(truth_path))["subjects"]
        rec = {}
        for s in subjects:
            train = [recs[n] for n in by_subject[s]]
            h = np.vstack([x["h"] for x in train])
            lo, hi = h.min(0), h.max(0)
            L = np.array(truth[s]["human_m"])
            W = np.array(truth[s]["robot_m"])
            inside = np.all((L >= lo) & (L <= hi), axis=1)
            rec[s] = {}
            for m in MODELS:
                f = fit(m, train, arms[by_subject[s][0]])
                rec[s][m] = float(np.sqrt(np.mean(np.sum((f(L[inside]) - W[inside]) ** 2, axis=1))) * 1000)
        out["recovery_mm"] = rec
    print(json.dumps(out, indent=1, sort_keys=True))


if __name__ == "__main__":
    main()

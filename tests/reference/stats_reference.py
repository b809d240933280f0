#!/usr/bin/env python3
"""Reference values for src/eval/stats.rs (tests/it/validate.rs hard-codes them):
scipy.stats.studentized_range and scipy.stats.f survival functions, and a
two-way ANOVA without replication by statsmodels' AnovaRM.

Run:  pip install scipy statsmodels pandas && python3 tests/reference/stats_reference.py
"""
import pandas as pd
from scipy.stats import f, studentized_range
from statsmodels.stats.anova import AnovaRM

for q, k, df in [(0.5, 4, 24), (2.0, 4, 24), (3.9, 4, 24), (5.5, 4, 24), (3.0, 3, 10), (4.2, 6, 60), (1.2, 2, 5), (7.0, 4, 35),
                 (8.30383857096378, 4, 6), (12.0, 4, 6), (2.0, 4, 3)]:
    print(f"studentized_range.sf({q}, {k}, {df}) = {studentized_range.sf(q, k, df)!r}")
for x, d1, d2 in [(1.58, 3, 24), (26.96, 3, 24), (4.76, 3, 35), (0.3, 2, 7)]:
    print(f"f.sf({x}, {d1}, {d2}) = {f.sf(x, d1, d2)!r}")
table = [[0.041, 0.024, 0.022, 0.019], [0.036, 0.027, 0.025, 0.024], [0.052, 0.031, 0.030, 0.026],
         [0.047, 0.030, 0.028, 0.031], [0.039, 0.022, 0.021, 0.020]]
rows = [{"subject": s, "model": m, "e": v} for s, row in enumerate(table) for m, v in enumerate(row)]
res = AnovaRM(pd.DataFrame(rows), "e", "subject", within=["model"]).fit().anova_table
print("AnovaRM F =", repr(float(res["F Value"].iloc[0])), "p =", repr(float(res["Pr > F"].iloc[0])),
      "df =", res["Num DF"].iloc[0], res["Den DF"].iloc[0])

# The studentized range grid of tests/it/studentized_range.rs: every (k, df, q)
# below, as Rust tuples (q, k, df, sf).
print("studentized range grid:")
for k in [2, 3, 4, 5, 8, 16]:
    for df in [1, 2, 3, 4, 5, 10, 24, 100, 10000]:
        for q in [0.3, 1.0, 2.0, 3.5, 5.0, 8.0, 15.0]:
            print(f"    ({q}, {k}.0, {df}.0, {float(studentized_range.sf(q, k, df))!r}),")

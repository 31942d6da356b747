"""report: what a run's case rows add up to, and the files and figures that show it.

Owns the cases table (table: cases.parquet, its columns, read back and checked, CSV), the
aggregates of its columns (metrics), the failure drivers (drivers), the summary and its files
(summary: expectations, summary.json, .md), JUnit (junit), report.html (html) and its
figures (figures), and one case's figures from its log (caseplots). May import campaign,
sim and logs; nothing of run or cli, and it prints nothing.
"""

"""The benchmark report: ``rlingua report`` (``torchrl_rlingua.results.report``), kept as a script.

    python benchmarks/report.py [--experiments NAME ...] [--tasks TASK ...] [--compare A B ...]

Regenerates ``benchmarks/results/summary.csv``, ``INDEX.md`` and each experiment's figures and
tables (``benchmarks/results/<task>/<experiment>.png``, ``.md``). See benchmarks/README.md.
"""
import sys

from torchrl_rlingua.results.report import main

if __name__ == "__main__":
    sys.exit(main())

"""Phase-1 measurements behind docs/phase1.md for several KL weights (beta).

    python benchmarks/phase1_beta.py                      # NAO, paper settings, default data
    python benchmarks/phase1_beta.py --betas 0 0.001 0.01
    python benchmarks/phase1_beta.py robot=baxter phase1.epochs=5 --betas 0 0.01 --json out.json

The benchmark itself is :func:`c3po.bench.phase1.beta_main` (shipped with the package).
"""

from __future__ import annotations

import sys

from c3po.bench.phase1 import beta_main

if __name__ == "__main__":
    sys.exit(beta_main())

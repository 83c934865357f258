#!/usr/bin/env python3
"""The paper's experiments: a thin command over cgopt_experiments (the same as `cgopt-experiments`).

python apps/experiments.py paper [--quick]        # every study of docs/results.md, docs rewritten
python apps/experiments.py strategies [--mesh 140x15x14x14] ...
python apps/experiments.py --help
"""

import sys

from cgopt_experiments.cli import main

if __name__ == "__main__":
    sys.exit(main())

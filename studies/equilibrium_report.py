"""Thin script: ``python studies/equilibrium_report.py [--quick] [--out DIR]`` is ``arecibo study equilibrium``."""

import sys

from arecibo_casadi.studies import run_study

if __name__ == "__main__":
    sys.exit(run_study("equilibrium", sys.argv[1:]))

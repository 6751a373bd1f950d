"""Thin script: ``python studies/modal_report.py [--quick] [--out DIR]`` is ``arecibo study modal``."""

import sys

from arecibo_casadi.studies import run_study

if __name__ == "__main__":
    sys.exit(run_study("modal", sys.argv[1:]))

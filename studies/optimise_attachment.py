"""Thin script: ``python studies/optimise_attachment.py [--quick] [--out DIR]`` is ``arecibo study optimise_attachment``."""

import sys

from arecibo_casadi.studies import run_study

if __name__ == "__main__":
    sys.exit(run_study("optimise_attachment", sys.argv[1:]))

#!/usr/bin/env python3
"""Import your own lake: an xyz survey CSV -> the project's .npz map (+ PNG).

    tools/import_survey.py survey.csv --out my_lake.npz [--resolution 0.1]

Same as `python -m training import-survey`; see `--help` for the options.
"""
import sys

from training.cli import main

if __name__ == "__main__":
    sys.exit(main(["import-survey", *sys.argv[1:]]))

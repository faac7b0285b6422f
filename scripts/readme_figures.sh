#!/usr/bin/env bash
# Draws the README's two figures again with the commands the README names, so
# that each image shows exactly the run or the models its text describes (run
# it after a default changes). Needs bikerider[plot] installed.
set -euo pipefail
cd "$(dirname "$0")/.."
bikerider simulate curve-entry --plot docs/curve_entry.png
bikerider eig --model whipple --compare --speeds 0:10:201 --plot docs/eigenvalues_three_models.png

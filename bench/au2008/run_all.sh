#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Reruns the measurements of README.md on every `mesh` file of MANIFEST.tsv and on the built-in
# synthetic examples: Au et al. 2008 in five settings, CGAL's MCF skeleton five times (each in a
# fresh process: its graph varies from run to run), then prints the README's tables.
# Usage: bench/au2008/run_all.sh [BUILD_DIR] [OUT_DIR]        (about 5 minutes on 2 cores)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build}" && pwd)
out=${2:-/tmp/au2008}
mkdir -p "$out"
out=$(cd "$out" && pwd)
data=$here/../../../shared/data/real
bin=$build/bench/tubemesh_au2008
mkdir -p "$out"
cd "$data"
files=$(awk -F'\t' 'NR > 1 && $14 ~ /^mesh/ {print $1}' MANIFEST.tsv)
examples="example:cylinder example:bent example:tortuous example:y example:trifurcation example:quadfurcation
  example:loop example:aneurysm example:stub example:capped"
run() {  # name, then the arguments
  name=$1
  shift
  "$bin" --no-mcf "$@" $files > "$out/real_$name.txt"
  "$bin" --no-mcf "$@" $examples > "$out/synth_$name.txt"
}
run default                              # s_L = 3, cotangents of faces under 1e-4 zeroed
run sl2 --sl 2                           # the paper's s_L = 2
run literal --sl 2 --degenerate 1e-10    # the paper's s_L, (almost) no degeneracy handling
run sl3_raw --sl 3 --degenerate 1e-10    # the brief's s_L, (almost) no degeneracy handling
run file_units --units file              # W_L0 = 1e-3 sqrt(A) in the file's own units
run cholmod --solver cholmod             # same as default, CHOLMOD supernodal LL^T
for i in 1 2 3 4 5; do
  for f in $files; do "$bin" --no-au "$f"; done > "$out/real_mcf$i.txt"
  for f in $examples; do "$bin" --no-au "$f"; done > "$out/synth_mcf$i.txt"
done
# Times for the table: Au (default) and MCF back to back on each file, three times each.
"$bin" --repeat 3 $files > "$out/real_paired.txt"
"$bin" --repeat 3 $examples > "$out/synth_paired.txt"
python3 "$here/make_table.py" "$out" real
python3 "$here/make_table.py" "$out" synth

#!/usr/bin/env bash
# The cost of each contact law, relative to hertz-mindlin: one random packing of N spheres
# (default 2,000) prepared once at 100 kPa, then, for each law, the same packing sheared back and
# forth (simple shear in xy, four stages of S steps, default 1,000; the contacts stick, slide,
# unload and reload) from the prepared state with its contacts started afresh for that law. One
# thread; the laws interleaved, R repeats (default 3), the best of each taken. Prints a table of
# particle-steps per second and the ratio to hertz-mindlin (docs/theory.md, "What each law costs").
# usage: bench/law_cost.sh [BUILD_DIR] [N] [S] [R]
set -euo pipefail
BUILD=${1:-build}
N=${2:-2000}
S=${3:-1000}
R=${4:-3}
GRANITE=$(realpath "$BUILD/granite")
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"

material='[[material]]
name = "sand"
young = "70GPa"
poisson = 0.25
density = "2650kg/m3"
friction_angle = 30
'
cat > prepare.toml <<EOF
name = "prepare"
$material
[law]
name = "hertz-mindlin"

[packing]
kind = "random"
count = $N
min_radius = "0.08mm"
max_radius = "0.12mm"
pressure = "100kPa"
packing_friction = 0.3

[[stage]]
name = "settle"
steps = 10

[output]
vtk = false
progress = false
EOF
"$GRANITE" run prepare.toml --out prepared --threads 1 > /dev/null

law_keys() {
  case $1 in
    linear) printf 'normal_stiffness = "2e5N/m"\nkt_over_kn = 0.7\n' ;;
    *) printf 'restitution = 0.8\n' ;;
  esac
}
laws="linear hertz-mindlin mindlin mindlin-deresiewicz mindlin-mdr"
for law in $laws; do
  {
    printf 'name = "%s"\n%s\n[law]\nname = "%s"\n%s\n' "$law" "$material" "$law" "$(law_keys "$law")"
    printf '[packing]\nkind = "file"\nfrom = "prepared"\ncontacts = false\n\n[integration]\nlocal_damping = 0.1\n\n'
    k=0
    for rate in 20 -20 20 -20; do
      k=$((k + 1))
      printf '[[stage]]\nname = "shear %s"\nsteps = %s\nvelocity_gradient = [[0, %s, 0], [0, 0, 0], [0, 0, 0]]\n\n' "$k" "$S" "$rate"
    done
    printf '[output]\ninterval = 1000\nvtk = false\nprogress = false\n'
  } > "$law.toml"
done

declare -A best
for ((r = 0; r < R; ++r)); do
  for law in $laws; do
    # granite run prints "... (packing T s, stages T s at X particle-steps/s) ...": the stages' rate.
    rate=$("$GRANITE" run "$law.toml" --out "out-$law" --force --threads 1 | sed -E 's/.* ([0-9.e+-]+) particle-steps\/s.*/\1/')
    if [[ -z ${best[$law]:-} ]] || awk -v a="$rate" -v b="${best[$law]}" 'BEGIN { exit !(a > b) }'; then best[$law]=$rate; fi
  done
done
printf '| law | particle-steps/s | cost relative to hertz-mindlin |\n|---|---|---|\n'
for law in $laws; do
  awk -v law="$law" -v a="${best[$law]}" -v h="${best[hertz-mindlin]}" 'BEGIN { printf "| %s | %.3g | %.2f |\n", law, a, h / a }'
done

#!/usr/bin/env bash
# The demo: installs what the build needs, builds grain, makes the built-in demo part and grain, and runs the main job
# with grain run; then quilts a generated swatch of studs on a plane and over the panel (mesh quilting). Outputs go to
# out/demo/ (or the folder given):
# scripts/demo.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/demo}
mkdir -p "$root/build" "$out"

"$root/scripts/setup.sh"
GRAIN_TARGET=grain "$root/scripts/build.sh" "$root/build/release"
grain=$root/build/release/tools/grain

echo "== the demo part: a car-interior-like panel, 0.1 mm edges"
"$grain" gen part --shape panel --edge 0.1 -o "$out/panel.stl"
"$grain" inspect "$out/panel.stl"

echo
echo "== the main job: grain run (ingest, normals, plan, apply, merge) with the built-in leather, 0.1 mm deep"
rm -f "$out/panel_grained.stl"
"$grain" run "$out/panel.stl" -o "$out/panel_grained.stl" --memory 1G \
  --report "$out/report.json" --preview "$out/preview.png"
"$grain" inspect "$out/panel_grained.stl"  # welds it: closed where the input was, the same boundary loops

echo
echo "== mesh quilting on a plane: a swatch of studs quilted over 60 x 40 mm, every stud whole"
"$grain" gen swatch --kind studs --pitch 2 -o "$out/studs_swatch.ply"
"$grain" quilt-elements "$out/studs_swatch.ply" -o "$out/studs_quilted.ply" --size 60x40 \
  --report "$out/studs_quilted.json"
"$grain" inspect "$out/studs_quilted.ply"

echo
echo "== mesh quilting over the die: the same studs quilted over the panel and baked into its grain (grain run --swatch)"
rm -f "$out/panel_studs.stl"
"$grain" run "$out/panel.stl" -o "$out/panel_studs.stl" --swatch "$out/studs_swatch.ply" --memory 1G \
  --report "$out/report_studs.json" --preview "$out/preview_studs.png" --elements-out "$out/panel_studs_elements.ply"

echo
echo "grained demo part: $out/panel_grained.stl (binary STL, the built-in leather 0.1 mm deep, draft-aware on the walls)"
echo "report:            $out/report.json (per stage time and memory, the regions, seam figures, displacement)"
echo "preview:           $out/preview.png (shaded from the ejection direction: look for seams in the grain; --preview-overlay marks them)"
echo "quilted elements:  $out/studs_quilted.ply (binary PLY, a face property 'element'; $out/studs_quilted.json: matching, census)"
echo "studs on the die:  $out/panel_studs.stl (the panel grained with leather and studs; $out/preview_studs.png;"
echo "                   $out/report_studs.json: 'elements' gives placed, merged, refused and the distortion)"

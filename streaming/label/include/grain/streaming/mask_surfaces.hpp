// The surfaces that mesh and group masks (core/mask.hpp) select faces by, read once per stage that evaluates masks:
// the label stage (the faces of each grain, so regions end at grain borders) and the mask stage (the grained set).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "grain/core/mask.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/manifest.hpp"

namespace grain::streaming {

/// Parses each text with parse_mask(); `option` names them in errors.
Result<std::vector<MaskSpec>> parse_masks(std::span<const std::string> texts, const char* option);

/// The hash each by_surface() mask among `masks` is known by in a stage's parameters, read without any surface: a
/// mesh mask's file hash, a group mask's the ingested input's (load_mask_surfaces() checks the input against it), so
/// a finished stage is found without reading a large input again. Errors: Io naming a mesh mask's file.
Result<std::vector<std::uint64_t>> mask_surface_hashes(std::span<const MaskSpec> masks, const WorkManifest& manifest);

/// Reads the surfaces of the by_surface() masks among `masks`, one per such mask, in order. Groups are read from
/// the input as ingest read it (the manifest's path and units), once for all of them, and the input must be the
/// one ingested (its hash); each keeps the faces of its group. Errors: InvalidArgument (a group the input does not
/// have, listing its groups; a changed input; a mask mesh without triangles), those of the mesh readers naming the
/// file.
Result<std::vector<SurfaceProximity>> load_mask_surfaces(std::span<const MaskSpec> masks, const WorkManifest& manifest,
                                                         double tolerance_mm);

}  // namespace grain::streaming

// Small named meshes for tests, as triangle soups (weld them with MeshWelder for ids).
#pragma once

#include <vector>

#include "grain/core/geometry.hpp"

namespace grain::test {

/// The unit cube [0,1]^3: 12 triangles, closed, outward, 8 distinct corners.
std::vector<Triangle> unit_cube();
/// A closed tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1): 4 triangles, outward.
std::vector<Triangle> tetrahedron();
/// The square [0,1]^2 at z = 0 as 2 triangles facing +z: 4 boundary edges, one loop.
std::vector<Triangle> open_square();
/// A cone of `segments` triangles from apex (0,0,1) to a unit circle at z = 0, open at the base, outward.
std::vector<Triangle> open_cone(int segments = 8);
/// Three triangles sharing the edge (0,0,0)-(1,0,0), like pages of a book: 1 non-manifold edge.
std::vector<Triangle> non_manifold_edge();
/// Two tetrahedra 10 mm apart: 2 components.
std::vector<Triangle> two_disjoint_tetrahedra();
/// open_square() plus a zero-area triangle with three distinct collinear corners on its bottom edge.
std::vector<Triangle> degenerate_triangle();
/// unit_cube() with its first triangle's orientation reversed: 3 orientation-inconsistent edges.
std::vector<Triangle> cube_with_flipped_triangle();

}  // namespace grain::test
